#pragma once
// FrameScreen: the capture thread's check of each frame a source delivers, before the frame
// enters the pipeline.
//  - Duplicate: the same sequence number and time stamp as the frame just before it (a driver
//    that hands out a buffer twice). Skipped: the tracker's filters would see no time pass, and
//    the frame would be counted and drawn twice.
//  - WrongSize: not the size of the stream (a corrupt buffer). Rejected: the tracker follows the
//    face from frame to frame in image coordinates, so one frame at another scale would throw its
//    search off for the frames after it.
//  - Resized: a camera that really changed size (renegotiated after a replug) sends the new size
//    frame after frame; the kSettle-th frame in a row of one new size is accepted and the stream
//    takes that size.
// The stream's size is the size of the first frame after construction or restart(). A corrupt
// frame first after a start cannot be told from a good one: it is taken, and the kSettle - 1
// good frames after it are rejected before the stream takes their size (not the whole stream).
// Requires: restart() whenever the source is (re)started (sequence numbers start afresh).
// Pure logic; not thread-safe (the capture thread owns one).

#include <chrono>
#include <cstdint>
#include <optional>

#include <opencv2/core/types.hpp>

namespace ftd::firmware {

class FrameScreen {
  public:
    enum class Verdict { Accept, Resized, Duplicate, WrongSize };
    static constexpr int kSettle = 3;

    Verdict check(std::uint64_t sequence, std::chrono::nanoseconds timestamp, cv::Size size) {
        const bool repeat = any_ && sequence == sequence_ && timestamp == timestamp_;
        sequence_ = sequence;
        timestamp_ = timestamp;
        if (repeat) return Verdict::Duplicate;
        if (!any_ || size == size_) {
            any_ = true;
            size_ = size;
            run_ = 0;
            return Verdict::Accept;
        }
        run_ = size == candidate_ ? run_ + 1 : 1;
        candidate_ = size;
        if (run_ < kSettle) return Verdict::WrongSize;
        size_ = size;
        run_ = 0;
        return Verdict::Resized;
    }

    void restart() { any_ = false; run_ = 0; }

    // The stream's size; nullopt before the first frame.
    std::optional<cv::Size> size() const { return any_ ? std::optional<cv::Size>(size_) : std::nullopt; }

  private:
    // Plain fields, no std::optional: GCC 12 warns (maybe-uninitialized) through optional here.
    bool any_ = false;  // a frame came since construction or restart(): the fields below are set
    std::uint64_t sequence_ = 0;
    std::chrono::nanoseconds timestamp_{0};
    cv::Size size_, candidate_;
    int run_ = 0;  // frames in a row of size candidate_
};

}  // namespace ftd::firmware
