#pragma once
// The pixel formats the camera drivers deliver and can convert to BGR and grey, and the stream
// format a source negotiated. Plain values; thread-safe as values are.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "core/common/result.hpp"

namespace ftd::drivers {

// Memory layouts, named by byte order in memory (not by DRM/libcamera naming, which is reversed).
enum class PixelFormat {
    Bgr24,   // B, G, R per pixel (OpenCV's CV_8UC3); V4L2 BGR3, libcamera RGB888
    Bgrx32,  // B, G, R, X per pixel; V4L2 XR24, libcamera XRGB8888
    Grey,    // one luma byte per pixel; V4L2 GREY, libcamera R8
    Yuyv,    // packed 4:2:2, Y0 U Y1 V; width must be even
    Nv12,    // 4:2:0, a Y plane then an interleaved UV plane; width and height must be even
    Mjpeg,   // one (motion) JPEG image per frame; compressed, size varies per frame
};

inline constexpr PixelFormat kAllPixelFormats[] = {PixelFormat::Bgr24, PixelFormat::Bgrx32,
                                                   PixelFormat::Grey,  PixelFormat::Yuyv,
                                                   PixelFormat::Nv12,  PixelFormat::Mjpeg};

// "BGR24", "BGRX32", "GREY", "YUYV", "NV12", "MJPEG".
std::string_view toString(PixelFormat format) noexcept;

// Case-insensitive; accepts the toString names and the common aliases bgr, bgrx, gray, yuy2,
// mjpg, jpeg. InvalidArgument naming the text and the accepted names otherwise.
Result<PixelFormat> parsePixelFormat(std::string_view text);

bool isCompressed(PixelFormat format) noexcept;

// Bytes per line of the first plane when the source adds no padding; 0 for MJPEG.
std::size_t packedStride(PixelFormat format, int width) noexcept;

// Bytes a frame of this format needs with the given stride (first-plane bytes per line); 0 for
// MJPEG, whose frames have no fixed size.
std::size_t minimumFrameBytes(PixelFormat format, int width, int height,
                              std::size_t stride) noexcept;

// V4L2 fourcc (V4L2_PIX_FMT_*) of a format, and back (V4L2_PIX_FMT_JPEG also maps to MJPEG).
std::uint32_t toV4l2Fourcc(PixelFormat format) noexcept;
std::optional<PixelFormat> fromV4l2Fourcc(std::uint32_t fourcc) noexcept;

// The four characters of a fourcc, non-printable bytes as '?', e.g. "YUYV", "H264".
std::string fourccToString(std::uint32_t fourcc);

// What a source negotiated: every frame of one configuration has this format and size (a
// misbehaving device may still deliver a frame that disagrees; consumers check Frame::info()).
struct StreamFormat {
    PixelFormat pixelFormat = PixelFormat::Bgr24;
    int width = 0;
    int height = 0;
    std::size_t stride = 0;  // bytes per line of the first plane; 0 for MJPEG
    double fps = 0;          // nominal frames per second; 0 when the source cannot say
    int bufferCount = 0;     // buffers the source cycles through (frames a consumer may hold)

    std::string describe() const;  // "YUYV 640x480 @ 30 fps, 4 buffers"
};

// What a caller asks of a source. Every field has a "source decides" value; a source gives the
// nearest it can do and configure() reports what it chose.
struct SourceConfig {
    int width = 0;   // 0: the source's default (640x480 for cameras, the clip's size for replay)
    int height = 0;  // 0: as width
    double fps = 0;  // 0: the source's default
    std::optional<PixelFormat> pixelFormat;  // unset: the source picks one it can convert
    int bufferCount = 4;                     // 2..32

    // InvalidArgument naming the field when a value is out of range.
    Result<void> validate() const;
};

inline constexpr int kDefaultCameraWidth = 640;
inline constexpr int kDefaultCameraHeight = 480;
inline constexpr int kMinBufferCount = 2;
inline constexpr int kMaxBufferCount = 32;

}  // namespace ftd::drivers
