#include "drivers/v4l2/v4l2_query.hpp"

#include <linux/videodev2.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <sstream>

namespace ftd::drivers {

namespace {

std::string fixedString(const std::uint8_t *s, std::size_t n) {
    const auto *c = reinterpret_cast<const char *>(s);
    return std::string(c, strnlen(c, n));
}

double intervalFps(const v4l2_fract &f) {
    return f.numerator == 0 ? 0.0 : static_cast<double>(f.denominator) / f.numerator;
}

// Intervals for one size, fastest first. Drivers without ENUM_FRAMEINTERVALS give none.
void enumIntervals(V4l2Device &dev, std::uint32_t fourcc, V4l2FrameSize &size) {
    for (std::uint32_t i = 0; i < 64; ++i) {
        v4l2_frmivalenum iv{};
        iv.index = i;
        iv.pixel_format = fourcc;
        iv.width = static_cast<std::uint32_t>(size.width);
        iv.height = static_cast<std::uint32_t>(size.height);
        if (dev.ioctl(VIDIOC_ENUM_FRAMEINTERVALS, &iv) != 0) break;
        if (iv.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
            size.fps.push_back(intervalFps(iv.discrete));
        } else {
            size.maxFps = intervalFps(iv.stepwise.min);  // shortest interval: fastest rate
            break;
        }
    }
    std::sort(size.fps.begin(), size.fps.end(), std::greater<>());
    if (!size.fps.empty()) size.maxFps = size.fps.front();
}

int clampStep(int want, int lo, int hi, int step) {
    if (step <= 0) step = 1;
    want = std::clamp(want, lo, hi);
    const int k = static_cast<int>(std::lround(static_cast<double>(want - lo) / step));
    return std::min(hi, lo + k * step);
}

struct Candidate {
    const V4l2FormatInfo *format = nullptr;
    int width = 0, height = 0;
    double maxFps = 0;  // 0: unknown
    long distance = 0;
    double shortfall = 0;
    int preference = 0;
};

int preferenceOf(PixelFormat f) {
    switch (f) {
        case PixelFormat::Bgr24:
            return 0;
        case PixelFormat::Bgrx32:
            return 1;
        case PixelFormat::Yuyv:
            return 2;
        case PixelFormat::Nv12:
            return 3;
        case PixelFormat::Mjpeg:
            return 4;
        case PixelFormat::Grey:
            return 5;
    }
    return 9;
}

// The size of `f` nearest (w, h), with its best known rate.
Candidate nearestSize(const V4l2FormatInfo &f, int w, int h) {
    Candidate c;
    c.format = &f;
    c.distance = std::numeric_limits<long>::max();
    for (const auto &s : f.sizes) {
        const long d = std::labs(s.width - w) + std::labs(s.height - h);
        // Ties go to the larger size: scaling down loses less than scaling up.
        if (d < c.distance || (d == c.distance && s.width * s.height > c.width * c.height)) {
            c.distance = d;
            c.width = s.width;
            c.height = s.height;
            c.maxFps = s.maxFps;
        }
    }
    if (f.range) {
        const auto &r = *f.range;
        const int rw = clampStep(w, r.minWidth, r.maxWidth, r.stepWidth);
        const int rh = clampStep(h, r.minHeight, r.maxHeight, r.stepHeight);
        const long d = std::labs(rw - w) + std::labs(rh - h);
        if (d < c.distance) {
            c.distance = d;
            c.width = rw;
            c.height = rh;
            c.maxFps = 0;
        }
    }
    return c;
}

std::string offeredList(const std::vector<V4l2FormatInfo> &formats) {
    std::string s;
    for (const auto &f : formats) {
        if (!s.empty()) s += ", ";
        s += f.pixelFormat ? std::string(toString(*f.pixelFormat)) : fourccToString(f.fourcc);
    }
    return s.empty() ? "nothing" : s;
}

}  // namespace

bool V4l2DeviceInfo::usable() const {
    if (!videoCapture || !streaming) return false;
    return std::any_of(formats.begin(), formats.end(),
                       [](const V4l2FormatInfo &f) { return f.pixelFormat.has_value(); });
}

Result<V4l2DeviceInfo> queryV4l2Device(V4l2Device &dev, const std::string &path) {
    V4l2DeviceInfo info;
    info.path = path;
    v4l2_capability cap{};
    if (const int e = dev.ioctl(VIDIOC_QUERYCAP, &cap); e != 0) {
        if (e == ENODEV) return makeError(ErrorCode::Disconnected, path + ": device unplugged", e);
        if (e == ENOTTY || e == EINVAL)
            return makeError(ErrorCode::Unsupported, path + ": not a V4L2 device", e);
        return makeError(ErrorCode::IoError, path + ": VIDIOC_QUERYCAP failed", e);
    }
    info.driver = fixedString(cap.driver, sizeof cap.driver);
    info.card = fixedString(cap.card, sizeof cap.card);
    info.busInfo = fixedString(cap.bus_info, sizeof cap.bus_info);
    info.capabilities =
        (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    info.videoCapture = (info.capabilities & V4L2_CAP_VIDEO_CAPTURE) != 0;
    info.multiplanarOnly =
        !info.videoCapture && (info.capabilities & V4L2_CAP_VIDEO_CAPTURE_MPLANE) != 0;
    info.streaming = (info.capabilities & V4L2_CAP_STREAMING) != 0;
    if (!info.videoCapture) return info;

    for (std::uint32_t i = 0; i < 256; ++i) {
        v4l2_fmtdesc d{};
        d.index = i;
        d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        const int e = dev.ioctl(VIDIOC_ENUM_FMT, &d);
        if (e == EINVAL) break;  // the end of the list
        if (e == ENODEV) return makeError(ErrorCode::Disconnected, path + ": device unplugged", e);
        if (e != 0) return makeError(ErrorCode::IoError, path + ": VIDIOC_ENUM_FMT failed", e);
        V4l2FormatInfo f;
        f.fourcc = d.pixelformat;
        f.description = fixedString(d.description, sizeof d.description);
        f.compressed = (d.flags & V4L2_FMT_FLAG_COMPRESSED) != 0;
        f.pixelFormat = fromV4l2Fourcc(d.pixelformat);
        for (std::uint32_t j = 0; j < 256; ++j) {
            v4l2_frmsizeenum s{};
            s.index = j;
            s.pixel_format = d.pixelformat;
            if (dev.ioctl(VIDIOC_ENUM_FRAMESIZES, &s) != 0) break;
            if (s.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
                V4l2FrameSize fs;
                fs.width = static_cast<int>(s.discrete.width);
                fs.height = static_cast<int>(s.discrete.height);
                enumIntervals(dev, d.pixelformat, fs);
                f.sizes.push_back(fs);
            } else {
                V4l2SizeRange r;
                r.minWidth = static_cast<int>(s.stepwise.min_width);
                r.maxWidth = static_cast<int>(s.stepwise.max_width);
                r.stepWidth = std::max(1, static_cast<int>(s.stepwise.step_width));
                r.minHeight = static_cast<int>(s.stepwise.min_height);
                r.maxHeight = static_cast<int>(s.stepwise.max_height);
                r.stepHeight = std::max(1, static_cast<int>(s.stepwise.step_height));
                f.range = r;
                break;
            }
        }
        info.formats.push_back(std::move(f));
    }
    return info;
}

std::string describeV4l2Capabilities(std::uint32_t caps) {
    static constexpr std::pair<std::uint32_t, const char *> kNames[] = {
        {V4L2_CAP_VIDEO_CAPTURE, "video-capture"},
        {V4L2_CAP_VIDEO_CAPTURE_MPLANE, "video-capture-mplane"},
        {V4L2_CAP_VIDEO_OUTPUT, "video-output"},
        {V4L2_CAP_VIDEO_M2M, "m2m"},
        {V4L2_CAP_VIDEO_M2M_MPLANE, "m2m-mplane"},
        {V4L2_CAP_META_CAPTURE, "metadata-capture"},
        {V4L2_CAP_READWRITE, "read-write"},
        {V4L2_CAP_STREAMING, "streaming"},
    };
    std::string s;
    for (const auto &[bit, name] : kNames) {
        if (!(caps & bit)) continue;
        if (!s.empty()) s += ' ';
        s += name;
    }
    return s.empty() ? "none" : s;
}

std::vector<V4l2ProbeEntry> probeV4l2Devices(V4l2System &system) {
    std::vector<V4l2ProbeEntry> out;
    for (const auto &path : system.listDevices()) {
        V4l2ProbeEntry e;
        e.path = path;
        auto dev = system.open(path);
        if (!dev) {
            e.error = dev.error().describe();
        } else {
            auto info = queryV4l2Device(**dev, path);
            if (info)
                e.info = std::move(*info);
            else
                e.error = info.error().describe();
            (*dev)->close();
        }
        out.push_back(std::move(e));
    }
    return out;
}

Result<V4l2Choice> chooseV4l2Format(const std::vector<V4l2FormatInfo> &formats,
                                    const SourceConfig &config) {
    const int w = config.width > 0    ? config.width
                  : config.height > 0 ? config.height * 4 / 3
                                      : kDefaultCameraWidth;
    const int h = config.height > 0  ? config.height
                  : config.width > 0 ? config.width * 3 / 4
                                     : kDefaultCameraHeight;
    std::vector<Candidate> candidates;
    for (const auto &f : formats) {
        if (!f.pixelFormat) continue;
        if (config.pixelFormat && *config.pixelFormat != *f.pixelFormat) continue;
        if (f.sizes.empty() && !f.range) continue;
        Candidate c = nearestSize(f, w, h);
        c.shortfall = config.fps > 0 && c.maxFps > 0 ? std::max(0.0, config.fps - c.maxFps) : 0;
        c.preference = preferenceOf(*f.pixelFormat);
        candidates.push_back(c);
    }
    if (candidates.empty()) {
        if (config.pixelFormat)
            return makeError(ErrorCode::Unsupported,
                             "format " + std::string(toString(*config.pixelFormat)) +
                                 " is not offered (the device offers " + offeredList(formats) +
                                 ")");
        return makeError(ErrorCode::Unsupported,
                         "no format this driver can convert (the device "
                         "offers " +
                             offeredList(formats) + ")");
    }
    const auto best = std::min_element(candidates.begin(), candidates.end(),
                                       [](const Candidate &a, const Candidate &b) {
                                           if (a.distance != b.distance)
                                               return a.distance < b.distance;
                                           if (a.shortfall != b.shortfall)
                                               return a.shortfall < b.shortfall;
                                           return a.preference < b.preference;
                                       });
    V4l2Choice choice;
    choice.fourcc = best->format->fourcc;
    choice.pixelFormat = *best->format->pixelFormat;
    choice.width = best->width;
    choice.height = best->height;
    choice.fps = config.fps;
    return choice;
}

}  // namespace ftd::drivers
