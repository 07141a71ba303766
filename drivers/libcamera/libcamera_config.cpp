#include "drivers/libcamera/libcamera_config.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace ftd::drivers {

namespace {

constexpr std::uint32_t fourcc(char a, char b, char c, char d) {
    return static_cast<std::uint32_t>(a) | (static_cast<std::uint32_t>(b) << 8) |
           (static_cast<std::uint32_t>(c) << 16) | (static_cast<std::uint32_t>(d) << 24);
}

// The values of libcamera::formats::* (DRM fourccs), without including libcamera here.
constexpr std::uint32_t kRgb888 = fourcc('R', 'G', '2', '4');
constexpr std::uint32_t kXrgb8888 = fourcc('X', 'R', '2', '4');
constexpr std::uint32_t kR8 = fourcc('R', '8', ' ', ' ');
constexpr std::uint32_t kYuyv = fourcc('Y', 'U', 'Y', 'V');
constexpr std::uint32_t kNv12 = fourcc('N', 'V', '1', '2');
constexpr std::uint32_t kMjpeg = fourcc('M', 'J', 'P', 'G');

}  // namespace

std::optional<PixelFormat> fromLibcameraFourcc(std::uint32_t f) noexcept {
    switch (f) {
        case kRgb888:
            return PixelFormat::Bgr24;
        case kXrgb8888:
            return PixelFormat::Bgrx32;
        case kR8:
            return PixelFormat::Grey;
        case kYuyv:
            return PixelFormat::Yuyv;
        case kNv12:
            return PixelFormat::Nv12;
        case kMjpeg:
            return PixelFormat::Mjpeg;
        default:
            return std::nullopt;
    }
}

std::uint32_t toLibcameraFourcc(PixelFormat format) noexcept {
    switch (format) {
        case PixelFormat::Bgr24:
            return kRgb888;
        case PixelFormat::Bgrx32:
            return kXrgb8888;
        case PixelFormat::Grey:
            return kR8;
        case PixelFormat::Yuyv:
            return kYuyv;
        case PixelFormat::Nv12:
            return kNv12;
        case PixelFormat::Mjpeg:
            return kMjpeg;
    }
    return 0;
}

Result<std::uint32_t> chooseLibcameraFormat(const std::vector<std::uint32_t> &offered,
                                            std::uint32_t proposed, const SourceConfig &config) {
    auto has = [&](std::uint32_t f) {
        return std::find(offered.begin(), offered.end(), f) != offered.end();
    };
    std::string list;
    for (auto f : offered) {
        if (!list.empty()) list += ", ";
        const auto ours = fromLibcameraFourcc(f);
        list += ours ? std::string(toString(*ours)) : fourccToString(f);
    }
    if (list.empty()) list = "nothing";
    if (config.pixelFormat) {
        const std::uint32_t want = toLibcameraFourcc(*config.pixelFormat);
        if (!has(want))
            return makeError(ErrorCode::Unsupported,
                             "format " + std::string(toString(*config.pixelFormat)) +
                                 " is not offered (the camera offers " + list + ")");
        return want;
    }
    if (fromLibcameraFourcc(proposed) && (offered.empty() || has(proposed))) return proposed;
    for (PixelFormat p : {PixelFormat::Bgr24, PixelFormat::Bgrx32, PixelFormat::Yuyv,
                          PixelFormat::Nv12, PixelFormat::Mjpeg, PixelFormat::Grey}) {
        if (has(toLibcameraFourcc(p))) return toLibcameraFourcc(p);
    }
    return makeError(ErrorCode::Unsupported,
                     "no format this driver can convert (the camera offers " + list + ")");
}

std::pair<std::int64_t, std::int64_t> frameDurationLimitsUs(double fps) noexcept {
    const auto us = static_cast<std::int64_t>(std::llround(1e6 / fps));
    return {us, us};
}

}  // namespace ftd::drivers
