#pragma once
// FrameSink: where frames (or any BGR/grey pictures) go out of the device: a video file, a
// folder of PNGs, or nowhere (the null sink, for benchmarks and dry runs).
//
//   open(format) -> write(...)* -> close()
//
// write() takes a BGR (CV_8UC3) or grey (CV_8UC1) cv::Mat of exactly the size given to open(),
// or a Frame (converted to BGR first). close() finishes the output and reports errors that only
// show at the end (a video's trailer); the destructor closes too but cannot report.
// Thread-safety: a sink is used from one thread at a time. No call throws.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "drivers/camera/frame.hpp"

namespace ftd::drivers {

struct SinkFormat {
    int width = 0;    // > 0
    int height = 0;   // > 0
    double fps = 25;  // > 0; the rate a video is played back at
    int jpegQuality = 80;  // 1..100: the JPEGs of an MJPEG video (.avi, .mkv)
};

class FrameSink {
  public:
    virtual ~FrameSink() = default;
    virtual std::string name() const = 0;
    // InvalidArgument for a bad format or when already open; IoError when the output cannot be
    // created (the message names the path).
    virtual Result<void> open(const SinkFormat &format) = 0;
    // InvalidArgument when not open, for an empty image, a type other than CV_8UC3/CV_8UC1, or a
    // size other than the open() size; IoError when writing fails.
    virtual Result<void> write(const cv::Mat &image, std::chrono::nanoseconds timestamp) = 0;
    // A no-op when not open.
    virtual Result<void> close() = 0;
    virtual std::int64_t framesWritten() const noexcept = 0;

    // The JPEG quality at which the sink stores each picture as a JPEG of its own (an MJPEG
    // video), 0 when it does not. A caller that already holds a picture's JPEG at this quality
    // (JpegEncoder) hands it to writeJpeg() and spares the sink encoding it again.
    virtual int storesJpegAt() const noexcept { return 0; }
    // Writes `jpeg` (a baseline JPEG of the open() size, as JpegEncoder makes; not decoded
    // here) as the next picture. InvalidArgument when not open, for an empty JPEG, or when the
    // sink does not store JPEGs (storesJpegAt() == 0); IoError when writing fails.
    virtual Result<void> writeJpeg(std::string_view jpeg, std::chrono::nanoseconds timestamp);

    // The frame's BGR picture (its conversion error otherwise) with its time stamp.
    Result<void> write(const Frame &frame);
};

// A video file; the codec follows the extension: .mp4, .m4v, .mov -> MPEG-4 Part 2 (mp4v,
// FFmpeg's encoder through OpenCV); .avi, .mkv -> Motion-JPEG: each picture a JPEG at
// SinkFormat::jpegQuality (JpegEncoder, or the caller's through writeJpeg()), put into the
// container by FFmpeg's muxer without re-encoding (its AVI muxer goes OpenDML past 1 GB). Frames go to a hidden temporary file beside the path, renamed over
// it by close(), so the path never holds half a video; closing after no frames leaves no file
// and says so (InvalidArgument). open() removes the temporaries of this path that earlier runs
// left when they died (same name pattern, same owner, their process gone). Time stamps are not
// stored: the video plays at SinkFormat::fps.
class VideoFileSink final : public FrameSink {
  public:
    explicit VideoFileSink(std::string path);
    ~VideoFileSink() override;
    std::string name() const override;
    Result<void> open(const SinkFormat &format) override;
    Result<void> write(const cv::Mat &image, std::chrono::nanoseconds timestamp) override;
    Result<void> close() override;
    std::int64_t framesWritten() const noexcept override { return written_; }
    int storesJpegAt() const noexcept override;
    Result<void> writeJpeg(std::string_view jpeg, std::chrono::nanoseconds timestamp) override;
    using FrameSink::write;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    std::string path_;
    std::int64_t written_ = 0;
};

// One PNG per frame, PREFIX000000.png, PREFIX000001.png, ... in a folder created if needed
// (existing files of the same names are replaced). Time stamps are not stored.
class ImageFolderSink final : public FrameSink {
  public:
    explicit ImageFolderSink(std::string folder, std::string prefix = "frame_");
    std::string name() const override;
    Result<void> open(const SinkFormat &format) override;
    Result<void> write(const cv::Mat &image, std::chrono::nanoseconds timestamp) override;
    Result<void> close() override;
    std::int64_t framesWritten() const noexcept override { return written_; }
    using FrameSink::write;

    std::string pathOf(std::int64_t index) const;  // the file frame `index` goes to

  private:
    std::string folder_, prefix_;
    SinkFormat format_;
    bool open_ = false;
    std::int64_t written_ = 0;
};

// Checks and counts frames, keeps nothing.
class NullSink final : public FrameSink {
  public:
    std::string name() const override { return "null"; }
    Result<void> open(const SinkFormat &format) override;
    Result<void> write(const cv::Mat &image, std::chrono::nanoseconds timestamp) override;
    Result<void> close() override;
    std::int64_t framesWritten() const noexcept override { return written_; }
    using FrameSink::write;

  private:
    SinkFormat format_;
    bool open_ = false;
    std::int64_t written_ = 0;
};

// A sink from a spec: "null", "video:PATH" (VideoFileSink), "images:FOLDER" (ImageFolderSink),
// or a bare PATH ending in a video extension. InvalidArgument naming the spec otherwise, or for
// a video extension the sink does not know.
Result<std::unique_ptr<FrameSink>> makeSink(std::string_view spec);

}  // namespace ftd::drivers
