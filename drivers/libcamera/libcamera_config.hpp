#pragma once
// The configuration logic of the libcamera source that needs no camera (and no libcamera
// headers): how libcamera's pixel formats map to ours, which viewfinder format to ask for, and
// the frame-duration limits that set a frame rate. Functions only; thread-safe.

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "core/common/result.hpp"
#include "drivers/camera/pixel_format.hpp"

namespace ftd::drivers {

// libcamera names formats as DRM does (by bit order in a little-endian word), so its RGB888 is
// B, G, R in memory, our Bgr24; XRGB8888 is our Bgrx32; R8 is GREY.
std::optional<PixelFormat> fromLibcameraFourcc(std::uint32_t fourcc) noexcept;
std::uint32_t toLibcameraFourcc(PixelFormat format) noexcept;

// The format to put in the viewfinder StreamConfiguration: the one requested (Unsupported when
// the stream does not offer it), else the camera's proposal when this driver converts it, else
// the first offered in the order BGR24, BGRX32, YUYV, NV12, MJPEG, GREY. Unsupported, listing
// what is offered, when nothing is convertible.
Result<std::uint32_t> chooseLibcameraFormat(const std::vector<std::uint32_t> &offered,
                                            std::uint32_t proposed, const SourceConfig &config);

// libcamera's FrameDurationLimits (minimum, maximum) in microseconds for a fixed rate.
// Requires fps > 0.
std::pair<std::int64_t, std::int64_t> frameDurationLimitsUs(double fps) noexcept;

}  // namespace ftd::drivers
