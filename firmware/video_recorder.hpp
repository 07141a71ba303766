#pragma once
// VideoRecorder: output.video written on a thread of its own ("ftd-record"), so that a slow disk
// (an SD card's write stalls) or an MPEG-4 encoder never holds up the output thread, which serves
// the page's viewers, the kiosk's screen and the UDP FAPs and is where the latency is measured.
//
// add() queues one avatar picture, with its JPEG when the output thread has it at the quality
// the sink stores (FrameSink::storesJpegAt(): an MJPEG .avi/.mkv then only muxes it); the thread
// writes them in order. The queue holds kDepth pictures and drops the oldest when full (counted:
// dropped()), so a stalled disk costs recorded frames, never memory or the live path's time.
// Ownership: owns the sink (already open). Thread-safety: add() from one producer thread;
// close() from the control thread once the producer is done; dropped()/written() from any.

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "drivers/sinks/frame_sink.hpp"
#include "firmware/bounded_queue.hpp"

namespace ftd::firmware {

class VideoRecorder {
  public:
    // About a third of a second at 30 fps: what a disk stall may take before frames are lost.
    static constexpr std::size_t kDepth = 12;

    // Requires an open sink. Starts the thread.
    explicit VideoRecorder(std::unique_ptr<drivers::FrameSink> sink);
    ~VideoRecorder();  // close()
    VideoRecorder(const VideoRecorder &) = delete;
    VideoRecorder &operator=(const VideoRecorder &) = delete;

    // The quality of the JPEGs the sink takes as they are (0: it wants pictures).
    int jpegQuality() const noexcept { return jpegQuality_; }
    // Queues `picture` (not copied: the caller must not write to it while it is held) or, when
    // the sink stores JPEGs at jpegQuality() and `jpeg` is given, only `jpeg` (the picture is
    // let go at once).
    void add(cv::Mat picture, std::shared_ptr<const std::string> jpeg);
    // Writes what is queued, ends the thread and finishes the file: the sink's close() error
    // (write failures are logged as they happen, as warnings). Idempotent.
    Result<void> close();

    std::uint64_t dropped() const { return queue_.drops(); }
    std::int64_t written() const noexcept { return written_; }

  private:
    struct Item {
        cv::Mat picture;
        std::shared_ptr<const std::string> jpeg;
    };
    void loop();

    std::unique_ptr<drivers::FrameSink> sink_;
    const int jpegQuality_;
    BoundedQueue<Item> queue_{kDepth};
    std::atomic<std::int64_t> written_{0};
    std::thread thread_;
    bool closed_ = false;
};

}  // namespace ftd::firmware
