#include "drivers/sinks/frame_sink.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

extern "C" {
#include <libavformat/avformat.h>
#include <libavutil/error.h>
}

#include "drivers/sinks/jpeg_encoder.hpp"

namespace ftd::drivers {

namespace {

namespace fs = std::filesystem;

std::string lowerExtension(const std::string &path) {
    std::string e = fs::path(path).extension().string();
    for (auto &c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

// The fourcc for a video extension, 0 when the extension is not one.
int videoFourcc(const std::string &ext) {
    if (ext == ".mp4" || ext == ".m4v" || ext == ".mov")
        return cv::VideoWriter::fourcc('m', 'p', '4', 'v');
    if (ext == ".avi" || ext == ".mkv") return cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
    return 0;
}

Result<void> checkFormat(const std::string &who, const SinkFormat &f) {
    if (f.width <= 0 || f.height <= 0 || f.width > 16384 || f.height > 16384)
        return makeError(ErrorCode::InvalidArgument, who + ": bad size " + std::to_string(f.width) +
                                                         "x" + std::to_string(f.height));
    if (!std::isfinite(f.fps) || f.fps <= 0 || f.fps > 1000)
        return makeError(ErrorCode::InvalidArgument, who + ": fps must be in (0, 1000]");
    if (f.jpegQuality < 1 || f.jpegQuality > 100)
        return makeError(ErrorCode::InvalidArgument, who + ": JPEG quality " +
                                                         std::to_string(f.jpegQuality) + " is not in 1..100");
    return {};
}

Result<void> checkImage(const std::string &who, bool open, const SinkFormat &f, const cv::Mat &m) {
    if (!open) return makeError(ErrorCode::InvalidArgument, who + ": write() before open()");
    if (m.empty()) return makeError(ErrorCode::InvalidArgument, who + ": empty image");
    if (m.type() != CV_8UC3 && m.type() != CV_8UC1)
        return makeError(
            ErrorCode::InvalidArgument,
            who + ": images must be 8-bit BGR or grey, got type " + std::to_string(m.type()));
    if (m.cols != f.width || m.rows != f.height)
        return makeError(ErrorCode::InvalidArgument,
                         who + ": image " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                             " does not match the sink's " + std::to_string(f.width) + "x" +
                             std::to_string(f.height));
    return {};
}

// The temporaries of earlier runs that died (kill -9, power loss) before close(): this sink's own
// name pattern (".STEM.partial-PID.EXT" beside the path), owned by this user, and left by a
// process that is gone. Half a video is unplayable, and the next run would never reuse it.
void removeStalePartials(const fs::path &dir, const std::string &stem, const std::string &ext) {
    const std::string prefix = "." + stem + ".partial-";
    std::error_code ec;
    for (const auto &e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        if (name.size() <= prefix.size() + ext.size() || name.compare(0, prefix.size(), prefix) != 0 ||
            lowerExtension(name) != ext) {
            continue;
        }
        const std::string pid = name.substr(prefix.size(), name.size() - prefix.size() - ext.size());
        if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos) continue;
        struct stat st {};
        if (::lstat(e.path().c_str(), &st) != 0 || !S_ISREG(st.st_mode) || st.st_uid != ::geteuid()) continue;
        const pid_t owner = static_cast<pid_t>(std::stol(pid));
        if (owner == ::getpid() || ::kill(owner, 0) == 0 || errno != ESRCH) continue;  // still writing
        fs::remove(e.path(), ec);
    }
}


std::string avError(int code) {
    char text[AV_ERROR_MAX_STRING_SIZE] = {};
    av_strerror(code, text, sizeof text);
    return text;
}

// Motion-JPEG pictures into an .avi or .mkv through FFmpeg's muxer: each JPEG is one packet, a
// key frame, stored as it comes (no decoding, no re-encoding).
class JpegMuxer {
  public:
    ~JpegMuxer() { abandon(); }
    // An empty string, else why it failed.
    std::string open(const std::string &path, const std::string &ext, const SinkFormat &f) {
        const char *container = ext == ".mkv" ? "matroska" : "avi";
        if (int e = avformat_alloc_output_context2(&out_, nullptr, container, path.c_str()); e < 0 || !out_)
            return "FFmpeg has no " + std::string(container) + " muxer (" + avError(e) + ")";
        stream_ = avformat_new_stream(out_, nullptr);
        if (!stream_) return "FFmpeg could not add a stream";
        AVCodecParameters *p = stream_->codecpar;
        p->codec_type = AVMEDIA_TYPE_VIDEO;
        p->codec_id = AV_CODEC_ID_MJPEG;
        p->width = f.width;
        p->height = f.height;
        p->format = AV_PIX_FMT_YUVJ420P;
        p->color_range = AVCOL_RANGE_JPEG;
        rate_ = av_d2q(f.fps, 1000000);
        stream_->time_base = av_inv_q(rate_);
        stream_->avg_frame_rate = rate_;
        stream_->r_frame_rate = rate_;
        if (int e = avio_open(&out_->pb, path.c_str(), AVIO_FLAG_WRITE); e < 0) return avError(e);
        if (int e = avformat_write_header(out_, nullptr); e < 0) return avError(e);
        packet_ = av_packet_alloc();
        if (!packet_) return "out of memory";
        return {};
    }
    std::string write(std::string_view jpeg) {
        packet_->data = reinterpret_cast<std::uint8_t *>(const_cast<char *>(jpeg.data()));
        packet_->size = static_cast<int>(jpeg.size());
        packet_->stream_index = stream_->index;
        packet_->pts = packet_->dts = next_++;
        packet_->duration = 1;
        packet_->flags = AV_PKT_FLAG_KEY;
        av_packet_rescale_ts(packet_, av_inv_q(rate_), stream_->time_base);
        const int e = av_write_frame(out_, packet_);
        av_packet_unref(packet_);  // the data is the caller's: nothing to free
        return e < 0 ? avError(e) : std::string();
    }
    std::string finish() {
        std::string why;
        if (out_ && out_->pb) {
            if (int e = av_write_trailer(out_); e < 0) why = avError(e);
            if (int e = avio_closep(&out_->pb); e < 0 && why.empty()) why = avError(e);
        }
        abandon();
        return why;
    }

  private:
    void abandon() {
        av_packet_free(&packet_);
        if (out_) {
            if (out_->pb) avio_closep(&out_->pb);
            avformat_free_context(out_);
            out_ = nullptr;
        }
    }
    AVFormatContext *out_ = nullptr;
    AVStream *stream_ = nullptr;
    AVPacket *packet_ = nullptr;
    AVRational rate_{25, 1};
    std::int64_t next_ = 0;
};

}  // namespace

Result<void> FrameSink::writeJpeg(std::string_view, std::chrono::nanoseconds) {
    return makeError(ErrorCode::InvalidArgument, name() + ": does not store JPEGs");
}

Result<void> FrameSink::write(const Frame &frame) {
    auto bgr = frame.bgr();
    if (!bgr) return bgr.error();
    return write(*bgr, frame.timestamp());
}

// VideoFileSink

struct VideoFileSink::Impl {
    cv::VideoWriter writer;             // .mp4, .m4v, .mov
    std::optional<JpegMuxer> mjpeg;      // .avi, .mkv
    std::optional<JpegEncoder> encoder;  // write(cv::Mat) into an MJPEG video
    cv::Mat bgr;                         // a grey picture made BGR
    std::string temp;
    SinkFormat format;
    bool open = false;
};

VideoFileSink::VideoFileSink(std::string path)
    : impl_(std::make_unique<Impl>()), path_(std::move(path)) {}

VideoFileSink::~VideoFileSink() {
    (void)close();
}

std::string VideoFileSink::name() const {
    return "video:" + path_;
}

Result<void> VideoFileSink::open(const SinkFormat &format) {
    const std::string who = "video sink " + path_;
    if (impl_->open) return makeError(ErrorCode::InvalidArgument, who + ": already open");
    if (auto ok = checkFormat(who, format); !ok) return ok;
    const std::string ext = lowerExtension(path_);
    const int fourcc = videoFourcc(ext);
    if (fourcc == 0)
        return makeError(ErrorCode::InvalidArgument,
                         who + ": unknown video extension '" + ext +
                             "' (expected .mp4, .m4v, .mov, .avi or .mkv)");
    const fs::path p(path_);
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        return makeError(ErrorCode::IoError, who + ": folder " + dir.string() + " does not exist");
    removeStalePartials(dir, p.stem().string(), ext);
    // The temporary keeps the extension: the writer picks the container by it.
    impl_->temp =
        (dir / ("." + p.stem().string() + ".partial-" + std::to_string(::getpid()) + ext)).string();
    if (ext == ".avi" || ext == ".mkv") {
        impl_->mjpeg.emplace();
        if (std::string why = impl_->mjpeg->open(impl_->temp, ext, format); !why.empty()) {
            impl_->mjpeg.reset();
            fs::remove(impl_->temp, ec);
            return makeError(ErrorCode::IoError, who + ": cannot create the video (" + why + ")");
        }
        if (!impl_->encoder || impl_->encoder->quality() != format.jpegQuality)
            impl_->encoder.emplace(format.jpegQuality);
    } else {
        bool ok = false;
        try {
            ok = impl_->writer.open(impl_->temp, cv::CAP_FFMPEG, fourcc, format.fps,
                                    cv::Size(format.width, format.height), true);
        } catch (const cv::Exception &) {
            ok = false;
        }
        if (!ok || !impl_->writer.isOpened()) {
            fs::remove(impl_->temp, ec);
            return makeError(ErrorCode::IoError, who + ": cannot create the video (FFmpeg refused it)");
        }
    }
    impl_->format = format;
    impl_->open = true;
    written_ = 0;
    return {};
}

Result<void> VideoFileSink::write(const cv::Mat &image, std::chrono::nanoseconds timestamp) {
    const std::string who = "video sink " + path_;
    if (auto ok = checkImage(who, impl_->open, impl_->format, image); !ok) return ok;
    const cv::Mat *bgr = &image;
    if (image.type() == CV_8UC1) {
        cv::cvtColor(image, impl_->bgr, cv::COLOR_GRAY2BGR);
        bgr = &impl_->bgr;
    }
    if (impl_->mjpeg) {
        auto jpeg = impl_->encoder->encode(*bgr);
        if (!jpeg) return makeError(jpeg.error().code, who + ": " + jpeg.error().message);
        return writeJpeg(**jpeg, timestamp);
    }
    try {
        impl_->writer.write(*bgr);
    } catch (const cv::Exception &e) {
        return makeError(ErrorCode::IoError, who + ": writing failed (" + e.err + ")");
    }
    ++written_;
    return {};
}

int VideoFileSink::storesJpegAt() const noexcept {
    return impl_->open && impl_->mjpeg ? impl_->format.jpegQuality : 0;
}

Result<void> VideoFileSink::writeJpeg(std::string_view jpeg, std::chrono::nanoseconds) {
    const std::string who = "video sink " + path_;
    if (!impl_->open) return makeError(ErrorCode::InvalidArgument, who + ": write() before open()");
    if (!impl_->mjpeg) return makeError(ErrorCode::InvalidArgument, who + ": an MPEG-4 video does not store JPEGs");
    if (jpeg.size() < 4) return makeError(ErrorCode::InvalidArgument, who + ": empty JPEG");
    if (std::string why = impl_->mjpeg->write(jpeg); !why.empty())
        return makeError(ErrorCode::IoError, who + ": writing failed (" + why + ")");
    ++written_;
    return {};
}

Result<void> VideoFileSink::close() {
    if (!impl_->open) return {};
    impl_->open = false;
    const std::string who = "video sink " + path_;
    if (impl_->mjpeg) {
        const std::string why = impl_->mjpeg->finish();
        impl_->mjpeg.reset();
        if (!why.empty()) {
            std::error_code ec;
            fs::remove(impl_->temp, ec);
            return makeError(ErrorCode::IoError, who + ": finishing the video failed (" + why + ")");
        }
    }
    try {
        impl_->writer.release();
    } catch (const cv::Exception &e) {
        std::error_code ec;
        fs::remove(impl_->temp, ec);
        return makeError(ErrorCode::IoError, who + ": finishing the video failed (" + e.err + ")");
    }
    std::error_code ec;
    if (written_ == 0) {
        // A video without frames does not play anywhere; leave nothing rather than that.
        fs::remove(impl_->temp, ec);
        return makeError(ErrorCode::InvalidArgument,
                         who + ": no frames were written; no file made");
    }
    const auto size = fs::file_size(impl_->temp, ec);
    if (ec || size == 0) {
        fs::remove(impl_->temp, ec);
        return makeError(ErrorCode::IoError, who + ": the video came out empty");
    }
    fs::rename(impl_->temp, path_, ec);
    if (ec) {
        fs::remove(impl_->temp, ec);
        return makeError(ErrorCode::IoError, who + ": cannot move the video into place");
    }
    return {};
}

// ImageFolderSink

ImageFolderSink::ImageFolderSink(std::string folder, std::string prefix)
    : folder_(std::move(folder)), prefix_(std::move(prefix)) {}

std::string ImageFolderSink::name() const {
    return "images:" + folder_;
}

std::string ImageFolderSink::pathOf(std::int64_t index) const {
    char digits[32];
    std::snprintf(digits, sizeof digits, "%06lld", static_cast<long long>(index));
    return (fs::path(folder_) / (prefix_ + digits + ".png")).string();
}

Result<void> ImageFolderSink::open(const SinkFormat &format) {
    const std::string who = "image sink " + folder_;
    if (open_) return makeError(ErrorCode::InvalidArgument, who + ": already open");
    if (auto ok = checkFormat(who, format); !ok) return ok;
    std::error_code ec;
    fs::create_directories(folder_, ec);
    if (ec || !fs::is_directory(folder_, ec))
        return makeError(ErrorCode::IoError, who + ": cannot create the folder");
    format_ = format;
    open_ = true;
    written_ = 0;
    return {};
}

Result<void> ImageFolderSink::write(const cv::Mat &image, std::chrono::nanoseconds) {
    const std::string who = "image sink " + folder_;
    if (auto ok = checkImage(who, open_, format_, image); !ok) return ok;
    const std::string path = pathOf(written_);
    bool ok = false;
    try {
        ok = cv::imwrite(path, image, {cv::IMWRITE_PNG_COMPRESSION, 1});
    } catch (const cv::Exception &) {
        ok = false;
    }
    if (!ok) return makeError(ErrorCode::IoError, who + ": cannot write " + path);
    ++written_;
    return {};
}

Result<void> ImageFolderSink::close() {
    open_ = false;
    return {};
}

// NullSink

Result<void> NullSink::open(const SinkFormat &format) {
    if (open_) return makeError(ErrorCode::InvalidArgument, "null sink: already open");
    if (auto ok = checkFormat("null sink", format); !ok) return ok;
    format_ = format;
    open_ = true;
    written_ = 0;
    return {};
}

Result<void> NullSink::write(const cv::Mat &image, std::chrono::nanoseconds) {
    if (auto ok = checkImage("null sink", open_, format_, image); !ok) return ok;
    ++written_;
    return {};
}

Result<void> NullSink::close() {
    open_ = false;
    return {};
}

Result<std::unique_ptr<FrameSink>> makeSink(std::string_view specView) {
    const std::string spec(specView);
    auto bad = [&](const std::string &why) {
        return makeError(ErrorCode::InvalidArgument, "sink: " + spec + ": " + why);
    };
    if (spec == "null") return std::unique_ptr<FrameSink>(std::make_unique<NullSink>());
    if (spec.rfind("video:", 0) == 0) {
        const std::string path = spec.substr(6);
        if (path.empty()) return bad("no path after 'video:'");
        if (videoFourcc(lowerExtension(path)) == 0)
            return bad("unknown video extension '" + lowerExtension(path) +
                       "' (expected .mp4, .m4v, .mov, .avi or .mkv)");
        return std::unique_ptr<FrameSink>(std::make_unique<VideoFileSink>(path));
    }
    if (spec.rfind("images:", 0) == 0) {
        const std::string folder = spec.substr(7);
        if (folder.empty()) return bad("no folder after 'images:'");
        return std::unique_ptr<FrameSink>(std::make_unique<ImageFolderSink>(folder));
    }
    if (videoFourcc(lowerExtension(spec)) != 0)
        return std::unique_ptr<FrameSink>(std::make_unique<VideoFileSink>(spec));
    return bad("expected null, video:PATH, images:FOLDER or a .mp4/.avi path");
}

}  // namespace ftd::drivers
