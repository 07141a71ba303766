#include "drivers/camera/pixel_format.hpp"

#include <linux/videodev2.h>

#include <cctype>
#include <cmath>
#include <sstream>

namespace ftd::drivers {

std::string_view toString(PixelFormat format) noexcept {
    switch (format) {
        case PixelFormat::Bgr24:
            return "BGR24";
        case PixelFormat::Bgrx32:
            return "BGRX32";
        case PixelFormat::Grey:
            return "GREY";
        case PixelFormat::Yuyv:
            return "YUYV";
        case PixelFormat::Nv12:
            return "NV12";
        case PixelFormat::Mjpeg:
            return "MJPEG";
    }
    return "?";
}

Result<PixelFormat> parsePixelFormat(std::string_view text) {
    std::string t;
    for (char c : text) t += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (t == "bgr" || t == "bgr24" || t == "bgr3") return PixelFormat::Bgr24;
    if (t == "bgrx" || t == "bgrx32" || t == "xr24") return PixelFormat::Bgrx32;
    if (t == "grey" || t == "gray" || t == "y8") return PixelFormat::Grey;
    if (t == "yuyv" || t == "yuy2") return PixelFormat::Yuyv;
    if (t == "nv12") return PixelFormat::Nv12;
    if (t == "mjpeg" || t == "mjpg" || t == "jpeg") return PixelFormat::Mjpeg;
    return makeError(ErrorCode::InvalidArgument,
                     "unknown pixel format '" + std::string(text) +
                         "' (expected bgr, bgrx, grey, yuyv, nv12 or mjpeg)");
}

bool isCompressed(PixelFormat format) noexcept {
    return format == PixelFormat::Mjpeg;
}

std::size_t packedStride(PixelFormat format, int width) noexcept {
    const auto w = static_cast<std::size_t>(width < 0 ? 0 : width);
    switch (format) {
        case PixelFormat::Bgr24:
            return 3 * w;
        case PixelFormat::Bgrx32:
            return 4 * w;
        case PixelFormat::Grey:
            return w;
        case PixelFormat::Yuyv:
            return 2 * w;
        case PixelFormat::Nv12:
            return w;
        case PixelFormat::Mjpeg:
            return 0;
    }
    return 0;
}

std::size_t minimumFrameBytes(PixelFormat format, int width, int height,
                              std::size_t stride) noexcept {
    if (width <= 0 || height <= 0) return 0;
    const auto h = static_cast<std::size_t>(height);
    const std::size_t line = packedStride(format, width);
    if (format == PixelFormat::Mjpeg) return 0;
    // The last line needs only its pixels, not its padding.
    if (format == PixelFormat::Nv12) return stride * (h + h / 2 - 1) + line;
    return stride * (h - 1) + line;
}

std::uint32_t toV4l2Fourcc(PixelFormat format) noexcept {
    switch (format) {
        case PixelFormat::Bgr24:
            return V4L2_PIX_FMT_BGR24;
        case PixelFormat::Bgrx32:
            return V4L2_PIX_FMT_XBGR32;
        case PixelFormat::Grey:
            return V4L2_PIX_FMT_GREY;
        case PixelFormat::Yuyv:
            return V4L2_PIX_FMT_YUYV;
        case PixelFormat::Nv12:
            return V4L2_PIX_FMT_NV12;
        case PixelFormat::Mjpeg:
            return V4L2_PIX_FMT_MJPEG;
    }
    return 0;
}

std::optional<PixelFormat> fromV4l2Fourcc(std::uint32_t fourcc) noexcept {
    switch (fourcc) {
        case V4L2_PIX_FMT_BGR24:
            return PixelFormat::Bgr24;
        case V4L2_PIX_FMT_XBGR32:
            return PixelFormat::Bgrx32;
        case V4L2_PIX_FMT_GREY:
            return PixelFormat::Grey;
        case V4L2_PIX_FMT_YUYV:
            return PixelFormat::Yuyv;
        case V4L2_PIX_FMT_NV12:
            return PixelFormat::Nv12;
        case V4L2_PIX_FMT_MJPEG:
        case V4L2_PIX_FMT_JPEG:
            return PixelFormat::Mjpeg;
        default:
            return std::nullopt;
    }
}

std::string fourccToString(std::uint32_t fourcc) {
    std::string s;
    for (int i = 0; i < 4; ++i) {
        const auto c = static_cast<unsigned char>((fourcc >> (8 * i)) & 0xff);
        s += std::isprint(c) ? static_cast<char>(c) : '?';
    }
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s;
}

std::string StreamFormat::describe() const {
    std::ostringstream os;
    os << toString(pixelFormat) << " " << width << "x" << height;
    if (fps > 0) os << " @ " << fps << " fps";
    os << ", " << bufferCount << (bufferCount == 1 ? " buffer" : " buffers");
    return os.str();
}

Result<void> SourceConfig::validate() const {
    if (width < 0 || width > 16384)
        return makeError(ErrorCode::InvalidArgument,
                         "width " + std::to_string(width) + " is outside 0..16384");
    if (height < 0 || height > 16384)
        return makeError(ErrorCode::InvalidArgument,
                         "height " + std::to_string(height) + " is outside 0..16384");
    if (!std::isfinite(fps) || fps < 0 || fps > 1000) {
        std::ostringstream os;
        os << "fps " << fps << " is outside 0..1000";
        return makeError(ErrorCode::InvalidArgument, os.str());
    }
    if (bufferCount < kMinBufferCount || bufferCount > kMaxBufferCount)
        return makeError(ErrorCode::InvalidArgument, "buffer count " + std::to_string(bufferCount) +
                                                         " is outside " +
                                                         std::to_string(kMinBufferCount) + ".." +
                                                         std::to_string(kMaxBufferCount));
    return {};
}

}  // namespace ftd::drivers
