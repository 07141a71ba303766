#pragma once
// Sources named by URI, so that configuration files and command lines pick the camera, the
// fake camera, and faults the same way:
//
//   uri      = "auto" [ "?" query ]                 the first camera found (libcamera, then V4L2)
//            | "v4l2:" device [ "?" query ]         device: a /dev path, or a card name
//            | "libcamera:" [ camera ] [ "?" query ] camera: index (0 = first) or id; empty = first
//            | "replay:" path [ "?" query ]         a video file, a folder of images or an image
//   query    = key "=" value *( "&" key "=" value )
//
//   keys of every source:
//     width, height   integers 1..16384         (SourceConfig; 0 = the source decides)
//     fps             number in (0, 1000]       (for replay: the playback rate)
//     format          bgr | bgrx | grey | yuyv | nv12 | mjpeg
//     buffers         integer 2..32
//     faults          a fault spec (fault_spec.hpp), e.g. faults=drop=0.1,stall=500@120
//   keys of replay only:
//     loop, realtime  0 | 1 | true | false | yes | no
//     first, last     frame indices >= 0 (last inclusive)
//     max_megapixels  integer 1..1000: larger frames are refused from the header (default 40)
//
// Device names, paths and values may use %XX escapes (a '?' or '&' in a path must). Keys may not
// repeat. Errors are InvalidArgument naming the URI and the part at fault, e.g.
//   source: v4l2:/dev/video0?fps=abc: 'fps' expects a number, got 'abc'
// Functions only; thread-safe.

#include <optional>
#include <string>
#include <string_view>

#include "core/common/result.hpp"
#include "drivers/camera/pixel_format.hpp"
#include "drivers/faults/fault_spec.hpp"
#include "drivers/replay/replay_source.hpp"

namespace ftd::drivers {

enum class SourceKind { Auto, V4l2, Libcamera, Replay };

std::string_view toString(SourceKind kind) noexcept;  // "auto", "v4l2", "libcamera", "replay"

struct SourceUri {
    SourceKind kind = SourceKind::Auto;
    std::string target;  // device path or card name; camera index or id; replay path (decoded)
    SourceConfig config;
    ReplayOptions replay;  // kind == Replay: path is target; loop, realtime, first, last
    std::optional<FaultSpec> faults;
    std::string text;  // the URI as given
};

Result<SourceUri> parseSourceUri(std::string_view uri);

}  // namespace ftd::drivers
