#pragma once
// What a V4L2 device offers (VIDIOC_QUERYCAP, ENUM_FMT, ENUM_FRAMESIZES, ENUM_FRAMEINTERVALS) and
// the choice of format, size and rate for a SourceConfig. Used by V4l2Source to negotiate, by
// ftd-probe to list devices and by the "auto" source to find a camera.
// Thread-safety: functions only; a device may be queried from one thread at a time.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/common/result.hpp"
#include "drivers/camera/pixel_format.hpp"
#include "drivers/v4l2/v4l2_device.hpp"

namespace ftd::drivers {

struct V4l2FrameSize {
    int width = 0;
    int height = 0;
    std::vector<double> fps;  // discrete rates, fastest first; empty when the driver lists none
    double maxFps = 0;        // fastest rate (from discrete or stepwise intervals); 0 unknown
};

// A STEPWISE or CONTINUOUS size range.
struct V4l2SizeRange {
    int minWidth = 0, maxWidth = 0, stepWidth = 1;
    int minHeight = 0, maxHeight = 0, stepHeight = 1;
};

struct V4l2FormatInfo {
    std::uint32_t fourcc = 0;
    std::string description;
    bool compressed = false;
    std::optional<PixelFormat> pixelFormat;  // set when this driver can convert the format
    std::vector<V4l2FrameSize> sizes;        // discrete sizes
    std::optional<V4l2SizeRange> range;      // or a range of sizes
};

struct V4l2DeviceInfo {
    std::string path;
    std::string driver, card, busInfo;
    std::uint32_t capabilities = 0;       // the node's device_caps (or capabilities on old drivers)
    bool videoCapture = false;            // single-planar video capture
    bool multiplanarOnly = false;         // capture only through the multi-planar API (unsupported)
    bool streaming = false;               // V4L2_CAP_STREAMING (mmap)
    std::vector<V4l2FormatInfo> formats;  // capture formats; empty for non-capture nodes

    bool usable() const;  // a capture node with streaming and at least one convertible format
};

// QUERYCAP, and for capture nodes every format, size and interval. Errors: Disconnected
// (ENODEV), Unsupported (not a V4L2 node: QUERYCAP fails with ENOTTY), IoError.
Result<V4l2DeviceInfo> queryV4l2Device(V4l2Device &device, const std::string &path);

// One line per fact, for people: "video-capture streaming" etc.
std::string describeV4l2Capabilities(std::uint32_t caps);

// Every node of the system with what it offers, or why it could not be queried.
struct V4l2ProbeEntry {
    std::string path;
    std::optional<V4l2DeviceInfo> info;
    std::string error;  // set when info is not
};
std::vector<V4l2ProbeEntry> probeV4l2Devices(V4l2System &system);

// The negotiation target for VIDIOC_S_FMT / S_PARM.
struct V4l2Choice {
    std::uint32_t fourcc = 0;
    PixelFormat pixelFormat = PixelFormat::Yuyv;
    int width = 0;
    int height = 0;
    double fps = 0;  // 0: leave the driver's rate
};

// Picks format, size and rate for `config` among `formats`:
//  - the format requested, or else the convertible formats by how near their nearest size is to
//    the request (default 640x480), then by whether they reach the requested rate, then in the
//    order BGR24, BGRX32, YUYV, NV12, MJPEG, GREY (cheapest conversion first; grey last);
//  - the size nearest the request (exact, nearest discrete, or clamped and stepped in a range).
// Unsupported naming the format and what the device offers when the requested format is not
// offered, or when the device offers nothing this driver can convert.
Result<V4l2Choice> chooseV4l2Format(const std::vector<V4l2FormatInfo> &formats,
                                    const SourceConfig &config);

}  // namespace ftd::drivers
