#include "drivers/replay/replay_source.hpp"

#include "drivers/files/image_file.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace ftd::drivers {

namespace {

namespace fs = std::filesystem;

constexpr double kDefaultImageFps = 25;
// Beyond this many frames a jump is a seek rather than decoding every frame on the way.
constexpr std::int64_t kSeekThreshold = 48;
constexpr const char *kImageExtensions[] = {".png", ".jpg", ".jpeg", ".bmp", ".ppm",
                                            ".pgm", ".tif", ".tiff", ".webp"};

Error replayError(ErrorCode code, const std::string &what) {
    return makeError(code, "replay: " + what);
}

// The refusal of frames beyond ReplayOptions::maxFramePixels, naming the size, the limit and the
// URI key that raises it.
std::optional<Error> checkFrameSize(const std::string &path, cv::Size size, std::int64_t maxPixels) {
    const std::int64_t pixels = std::int64_t{size.width} * size.height;
    if (pixels <= maxPixels) return std::nullopt;
    std::ostringstream os;
    os.precision(1);
    os << std::fixed << path << ": frames of " << size.width << "x" << size.height << " ("
       << pixels / 1e6 << " megapixels) are larger than the " << maxPixels / 1e6
       << " allowed (the source URI's max_megapixels=N raises the limit)";
    return replayError(ErrorCode::InvalidArgument, os.str());
}

std::string lowerExt(const fs::path &p) {
    std::string e = p.extension().string();
    for (auto &c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

bool isImageFile(const fs::path &p) {
    const std::string e = lowerExt(p);
    return std::any_of(std::begin(kImageExtensions), std::end(kImageExtensions),
                       [&](const char *x) { return e == x; });
}

// Names compared with digit runs by value, so frame2.png comes before frame10.png.
bool naturalLess(const std::string &a, const std::string &b) {
    std::size_t i = 0, j = 0;
    while (i < a.size() && j < b.size()) {
        if (std::isdigit(static_cast<unsigned char>(a[i])) &&
            std::isdigit(static_cast<unsigned char>(b[j]))) {
            std::size_t i2 = i, j2 = j;
            while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
            while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
            std::string x = a.substr(i, i2 - i), y = b.substr(j, j2 - j);
            x.erase(0, std::min(x.find_first_not_of('0'), x.size()));
            y.erase(0, std::min(y.find_first_not_of('0'), y.size()));
            if (x.size() != y.size()) return x.size() < y.size();
            if (x != y) return x < y;
            i = i2;
            j = j2;
        } else {
            if (a[i] != b[j]) return a[i] < b[j];
            ++i;
            ++j;
        }
    }
    return a.size() - i < b.size() - j;
}

// A sequence of pictures with a read position.
class Clip {
  public:
    virtual ~Clip() = default;
    // The picture at the read position, then advances. nullopt at the end; an error for a
    // picture that cannot be read (the position still advances).
    virtual Result<std::optional<cv::Mat>> read() = 0;
    // Advances without producing the picture; false at the end.
    virtual bool skip() = 0;
    virtual Result<void> seek(std::int64_t index) = 0;
    std::int64_t count = -1;  // -1: unknown
    double fps = 0;
    cv::Size size;
};

class ImageClip final : public Clip {
  public:
    ImageClip(std::vector<std::string> files, std::int64_t maxPixels) : files_(std::move(files)) {
        count = static_cast<std::int64_t>(files_.size());
        fps = kDefaultImageFps;
        limits_.maxPixels = maxPixels;
        limits_.raisedBy = "the source URI's max_megapixels=N";
    }
    Result<void> open() {
        auto first = readImageFile(files_.front(), limits_);
        if (!first) return replayError(first.error().code, "cannot read image: " + first.error().message);
        size = first->size();
        return {};
    }
    Result<std::optional<cv::Mat>> read() override {
        if (pos_ >= count) return std::optional<cv::Mat>();
        const std::string &file = files_[static_cast<std::size_t>(pos_++)];
        auto read = readImageFile(file, limits_);
        if (!read) return replayError(read.error().code, "cannot read image: " + read.error().message);
        cv::Mat m = std::move(*read);
        if (m.size() != size) {
            std::ostringstream os;
            os << file << " is " << m.cols << "x" << m.rows << ", the clip is " << size.width << "x"
               << size.height;
            return replayError(ErrorCode::ParseError, os.str());
        }
        return std::optional<cv::Mat>(std::move(m));
    }
    bool skip() override {
        if (pos_ >= count) return false;
        ++pos_;
        return true;
    }
    Result<void> seek(std::int64_t index) override {
        pos_ = std::clamp<std::int64_t>(index, 0, count);
        return {};
    }

  private:
    std::vector<std::string> files_;
    ImageLimits limits_;
    std::int64_t pos_ = 0;
};

class VideoClip final : public Clip {
  public:
    VideoClip(std::string path, std::int64_t maxPixels) : path_(std::move(path)), maxPixels_(maxPixels) {}
    Result<void> open() {
        if (!reopen())
            return replayError(ErrorCode::ParseError,
                               path_ + " is not a video that OpenCV's FFmpeg backend can read");
        const double n = cap_.get(cv::CAP_PROP_FRAME_COUNT);
        count = std::isfinite(n) && n >= 1 ? static_cast<std::int64_t>(std::llround(n)) : -1;
        const double f = cap_.get(cv::CAP_PROP_FPS);
        fps = std::isfinite(f) && f > 0 && f <= 1000 ? f : 0;
        size = {static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_WIDTH)),
                static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_HEIGHT))};
        // The header's size is known before any frame is decoded.
        if (auto refused = checkFrameSize(path_, size, maxPixels_)) return *refused;
        if (size.width <= 0 || size.height <= 0) {
            auto first = read();
            if (!first) return first.error();
            if (!first->has_value())
                return replayError(ErrorCode::ParseError, path_ + " holds no frames");
            size = (*first)->size();
            if (!reopen()) return replayError(ErrorCode::IoError, "cannot reopen " + path_);
        }
        return {};
    }
    Result<std::optional<cv::Mat>> read() override {
        cv::Mat m;  // a fresh Mat: the previous one may still be held by a consumer
        bool ok = false;
        try {
            ok = cap_.read(m);
        } catch (const cv::Exception &) {
            ok = false;
        }
        if (!ok || m.empty()) return std::optional<cv::Mat>();
        ++pos_;
        // A stream may change its size midway (a new sequence header): each frame is held to it.
        if (auto refused = checkFrameSize(path_, m.size(), maxPixels_)) return *refused;
        if (m.type() != CV_8UC3) {
            cv::Mat bgr;
            if (m.channels() == 1)
                cv::cvtColor(m, bgr, cv::COLOR_GRAY2BGR);
            else if (m.channels() == 4)
                cv::cvtColor(m, bgr, cv::COLOR_BGRA2BGR);
            else
                return replayError(ErrorCode::ParseError, path_ + ": unexpected frame type");
            m = bgr;
        }
        return std::optional<cv::Mat>(std::move(m));
    }
    bool skip() override {
        bool ok = false;
        try {
            ok = cap_.grab();
        } catch (const cv::Exception &) {
            ok = false;
        }
        if (ok) ++pos_;
        return ok;
    }
    Result<void> seek(std::int64_t index) override {
        if (index == pos_) return {};
        if (index > pos_ && index - pos_ <= kSeekThreshold) {
            while (pos_ < index)
                if (!skip()) return {};  // at the end: the next read() says so
            return {};
        }
        // Reopening is the one exact way back to the start; other jumps use FFmpeg's seek,
        // which OpenCV makes frame-accurate by decoding forward from the previous key frame.
        if (!reopen()) return replayError(ErrorCode::IoError, "cannot reopen " + path_);
        if (index > 0 && !cap_.set(cv::CAP_PROP_POS_FRAMES, static_cast<double>(index))) {
            while (pos_ < index)
                if (!skip()) return {};
        }
        pos_ = index;
        return {};
    }

  private:
    bool reopen() {
        try {
            cap_.release();
            pos_ = 0;
            return cap_.open(path_, cv::CAP_FFMPEG) && cap_.isOpened();
        } catch (const cv::Exception &) {
            return false;
        }
    }
    std::string path_;
    std::int64_t maxPixels_;
    cv::VideoCapture cap_;
    std::int64_t pos_ = 0;
};

Result<std::unique_ptr<Clip>> openClip(const std::string &path, std::int64_t maxPixels) {
    std::error_code ec;
    const fs::path p(path);
    if (path.empty()) return replayError(ErrorCode::InvalidArgument, "no path given");
    const auto st = fs::status(p, ec);
    if (ec || !fs::exists(st))
        return replayError(ErrorCode::NotFound, "no such file or folder: " + path);
    if (fs::is_directory(st)) {
        std::vector<std::string> files;
        for (const auto &e : fs::directory_iterator(p, ec))
            if (e.is_regular_file(ec) && isImageFile(e.path())) files.push_back(e.path().string());
        if (ec) return replayError(ErrorCode::IoError, "cannot list folder " + path);
        if (files.empty())
            return replayError(ErrorCode::NotFound,
                               "no images (.png, .jpg, .jpeg, .bmp, .ppm, .pgm, .tif, .tiff, "
                               ".webp) in folder " +
                                   path);
        std::sort(files.begin(), files.end(), naturalLess);
        auto clip = std::make_unique<ImageClip>(std::move(files), maxPixels);
        if (auto ok = clip->open(); !ok) return ok.error();
        return std::unique_ptr<Clip>(std::move(clip));
    }
    if (isImageFile(p)) {
        auto clip = std::make_unique<ImageClip>(std::vector<std::string>{path}, maxPixels);
        if (auto ok = clip->open(); !ok) return ok.error();
        return std::unique_ptr<Clip>(std::move(clip));
    }
    auto clip = std::make_unique<VideoClip>(path, maxPixels);
    if (auto ok = clip->open(); !ok) return ok.error();
    return std::unique_ptr<Clip>(std::move(clip));
}

}  // namespace

struct ReplaySource::Impl {
    ReplayOptions options;
    std::shared_ptr<Clock> clock;
    std::unique_ptr<Clip> clip;
    StreamFormat format;
    bool configured = false;
    bool started = false;
    bool ended = false;
    bool freshRun = true;      // the next frame is the first of a start()..stop() run
    std::int64_t length = -1;  // frames in one pass (first..last); -1 unknown
    std::int64_t next = 0;     // play index the decoder returns next
    std::int64_t base = 0;     // a play index where a pass starts
    std::int64_t lastDelivered = -1;
    bool anchored = false;
    std::chrono::nanoseconds anchor{0};  // clock time of play index 0 (real time)

    std::chrono::nanoseconds mediaTime(std::int64_t k) const {
        return std::chrono::nanoseconds(std::llround(static_cast<double>(k) * 1e9 / format.fps));
    }
    std::chrono::nanoseconds due(std::int64_t k) const { return anchor + mediaTime(k); }

    // The latest play index due at `now`.
    std::int64_t liveIndex(std::chrono::nanoseconds now) const {
        if (now < anchor) return -1;
        auto k = static_cast<std::int64_t>(
            std::floor(static_cast<double>((now - anchor).count()) * format.fps / 1e9));
        while (due(k + 1) <= now) ++k;
        while (k > 0 && due(k) > now) --k;
        return k;
    }

    Result<StreamFormat> configure(const SourceConfig &c) {
        if (started)
            return replayError(ErrorCode::InvalidArgument,
                               "configure() while started; stop() first");
        if (auto ok = c.validate(); !ok)
            return replayError(ErrorCode::InvalidArgument, ok.error().message);
        if (c.pixelFormat && *c.pixelFormat != PixelFormat::Bgr24 &&
            *c.pixelFormat != PixelFormat::Grey)
            return replayError(ErrorCode::Unsupported, "produces BGR24 or GREY frames, not " +
                                                           std::string(toString(*c.pixelFormat)));
        const auto &o = options;
        if (o.firstFrame < 0)
            return replayError(ErrorCode::InvalidArgument,
                               "first=" + std::to_string(o.firstFrame) + " is negative");
        if (o.lastFrame >= 0 && o.lastFrame < o.firstFrame)
            return replayError(ErrorCode::InvalidArgument,
                               "last=" + std::to_string(o.lastFrame) +
                                   " is before first=" + std::to_string(o.firstFrame));
        if (!std::isfinite(o.fps) || o.fps < 0 || o.fps > 1000)
            return replayError(ErrorCode::InvalidArgument, "fps must be in 0..1000");
        if (o.maxFramePixels < 1)
            return replayError(ErrorCode::InvalidArgument, "maxFramePixels must be at least 1");
        auto opened = openClip(o.path, o.maxFramePixels);
        if (!opened) return opened.error();
        auto newClip = std::move(*opened);
        const std::int64_t n = newClip->count;
        if (n > 0 && o.firstFrame >= n)
            return replayError(ErrorCode::InvalidArgument,
                               "first=" + std::to_string(o.firstFrame) + " is past the end of " +
                                   o.path + " (" + std::to_string(n) + " frames)");
        if (n > 0 && o.lastFrame >= n)
            return replayError(ErrorCode::InvalidArgument,
                               "last=" + std::to_string(o.lastFrame) + " is past the end of " +
                                   o.path + " (" + std::to_string(n) + " frames)");
        if (auto ok = newClip->seek(o.firstFrame); !ok) return ok.error();
        clip = std::move(newClip);
        length = o.lastFrame >= 0 ? o.lastFrame - o.firstFrame + 1 : n > 0 ? n - o.firstFrame : -1;

        StreamFormat f;
        f.pixelFormat = c.pixelFormat.value_or(PixelFormat::Bgr24);
        const cv::Size s = clip->size;
        f.width = c.width > 0 ? c.width
                  : c.height > 0
                      ? static_cast<int>(std::lround(1.0 * s.width * c.height / s.height))
                      : s.width;
        f.height = c.height > 0  ? c.height
                   : c.width > 0 ? static_cast<int>(std::lround(1.0 * s.height * c.width / s.width))
                                 : s.height;
        f.stride = packedStride(f.pixelFormat, f.width);
        f.fps = c.fps > 0       ? c.fps
                : o.fps > 0     ? o.fps
                : clip->fps > 0 ? clip->fps
                                : kDefaultImageFps;
        f.bufferCount = c.bufferCount;
        format = f;
        next = 0;
        base = 0;
        lastDelivered = -1;
        ended = false;
        anchored = false;
        configured = true;
        return format;
    }

    // At the end of a pass the decoder goes back to the first frame for the next one.
    Result<void> afterRead() {
        if (options.loop && length > 0 && (next - base) % length == 0)
            return clip->seek(options.firstFrame);
        return {};
    }

    // Moves the clip to play index `target` (>= next) and decodes it; nullopt at the end.
    // Play index k is frame firstFrame + (k - base) % length of the clip; base moves only when
    // a looping file turns out shorter than its container said.
    Result<std::optional<cv::Mat>> decodeAt(std::int64_t target) {
        for (int guard = 0; guard < 3; ++guard) {
            if (length > 0) {
                if (!options.loop && target - base >= length) return std::optional<cv::Mat>();
                const bool samePass = (target - base) / length == (next - base) / length;
                if (!samePass || target - next > kSeekThreshold) {
                    if (auto ok = clip->seek(options.firstFrame + (target - base) % length); !ok)
                        return ok.error();
                    next = target;
                }
            }
            bool atEnd = false;
            while (next < target && !atEnd) {
                if (clip->skip())
                    ++next;
                else
                    atEnd = true;
            }
            if (!atEnd) {
                auto m = clip->read();
                if (!m || m->has_value()) {
                    ++next;  // past an unreadable picture too, so the next call goes on
                    if (auto ok = afterRead(); !ok) return ok.error();
                    return m;
                }
            }
            // The file ended before its container said, or it did not say: the frames read in
            // this pass are the whole clip.
            const std::int64_t read = length > 0 ? (next - base) % length : next - base;
            if (read == 0)
                return replayError(ErrorCode::ParseError, options.path + " yields no frames");
            length = read;
            if (!options.loop) return std::optional<cv::Mat>();
            base = next;
            if (auto ok = clip->seek(options.firstFrame); !ok) return ok.error();
        }
        return replayError(ErrorCode::ParseError, options.path + " yields no frames");
    }

    Result<void> start() {
        if (started) return {};
        if (!configured) {
            if (auto r = configure(SourceConfig{}); !r) return r.error();
        }
        if (options.realtime && !anchored) {
            anchor = clock->now();
            anchored = true;
        }
        started = true;
        freshRun = true;
        return {};
    }

    Error endError() const {
        return replayError(
            ErrorCode::Disconnected,
            "end of " + options.path + " after " + std::to_string(lastDelivered + 1) + " frames");
    }

    Result<Frame> nextFrame(std::chrono::milliseconds timeout) {
        if (!started) return replayError(ErrorCode::InvalidArgument, "nextFrame() before start()");
        if (ended) return endError();
        std::int64_t target = lastDelivered + 1;
        if (options.realtime) {
            const auto now = clock->now();
            const auto deadline =
                now + std::chrono::duration_cast<std::chrono::nanoseconds>(timeout);
            const std::int64_t live = liveIndex(now);
            if (live < target) {
                const auto when = due(target);
                if (when > deadline) {
                    clock->sleepUntil(deadline);
                    return replayError(
                        ErrorCode::Timeout,
                        "no frame within " + std::to_string(timeout.count()) + " ms");
                }
                clock->sleepUntil(when);
            }
            target = std::max(target, liveIndex(clock->now()));
        }
        if (target < next) target = next;  // a read error already moved past a frame
        auto m = decodeAt(target);
        if (!m) return m.error();
        if (!m->has_value()) {
            ended = true;
            return endError();
        }
        cv::Mat img = std::move(**m);
        if (img.cols != format.width || img.rows != format.height) {
            cv::Mat r;
            cv::resize(img, r, {format.width, format.height}, 0, 0,
                       format.width < img.cols ? cv::INTER_AREA : cv::INTER_LINEAR);
            img = r;
        }
        if (format.pixelFormat == PixelFormat::Grey) {
            cv::Mat g;
            cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
            img = g;
        }
        const std::uint64_t dropped =
            freshRun ? 0 : static_cast<std::uint64_t>(target - lastDelivered - 1);
        freshRun = false;
        lastDelivered = target;
        const auto ts = options.realtime ? due(target) : mediaTime(target);
        Frame f = Frame::fromMat(img, static_cast<std::uint64_t>(target), ts);
        f.setDropped(dropped);
        return f;
    }
};

ReplaySource::ReplaySource(ReplayOptions options, std::shared_ptr<Clock> clock)
    : impl_(std::make_unique<Impl>()) {
    impl_->options = std::move(options);
    impl_->clock = clock ? std::move(clock) : makeSteadyClock();
}

ReplaySource::~ReplaySource() = default;

std::string ReplaySource::name() const {
    return "replay:" + impl_->options.path;
}

Result<StreamFormat> ReplaySource::configure(const SourceConfig &config) {
    return impl_->configure(config);
}

Result<void> ReplaySource::start() {
    return impl_->start();
}

void ReplaySource::stop() noexcept {
    impl_->started = false;
}

Result<Frame> ReplaySource::nextFrame(std::chrono::milliseconds timeout) {
    return impl_->nextFrame(timeout);
}

bool ReplaySource::endOfStream() const noexcept {
    return impl_->ended;
}

std::int64_t ReplaySource::clipFrameCount() const noexcept {
    return impl_->clip ? impl_->clip->count : -1;
}

double ReplaySource::clipFps() const noexcept {
    return impl_->clip ? impl_->clip->fps : 0;
}

}  // namespace ftd::drivers
