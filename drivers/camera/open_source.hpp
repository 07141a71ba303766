#pragma once
// The source factory: a URI (source_uri.hpp) to a configured FrameSource, ready to start().
//
// What the sources need from the outside comes in a SourceEnvironment, so that nothing is
// global and tests can swap the kernel for the simulated V4L2 device and the clock for a
// ManualClock. Make one environment per process and keep it: it holds the process's only
// libcamera context once a libcamera source (or "auto") asked for it.
// Thread-safety: openSource() with one environment from one thread at a time.

#include <memory>
#include <string_view>

#include "core/common/result.hpp"
#include "drivers/camera/clock.hpp"
#include "drivers/camera/frame_source.hpp"
#include "drivers/libcamera/libcamera_source.hpp"
#include "drivers/v4l2/v4l2_device.hpp"

namespace ftd::drivers {

struct SourceEnvironment {
    std::shared_ptr<V4l2System> v4l2 = makeLinuxV4l2System();
    bool useLibcamera = true;  // false: libcamera: URIs fail and "auto" looks at V4L2 only
    std::shared_ptr<LibcameraContext> libcamera;       // made on first use when null
    std::shared_ptr<Clock> clock = makeSteadyClock();  // paces replay and faults

    // The libcamera context, made now if needed. Unsupported when useLibcamera is false.
    Result<std::shared_ptr<LibcameraContext>> libcameraContext();
};

// Parses the URI, makes the source (wrapped in a FaultySource when the URI has faults=) and
// configures it with the URI's settings. Errors start with "source: URI: ": the URI's own
// errors (InvalidArgument), and the source's configure() errors (NotFound, Busy, Unsupported...).
// "auto" takes the first libcamera camera, else the first V4L2 node that can capture in a
// format this driver converts; NotFound saying what was looked at when there is none.
Result<std::unique_ptr<FrameSource>> openSource(std::string_view uri, SourceEnvironment &env);

}  // namespace ftd::drivers
