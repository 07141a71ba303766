#include "firmware/video_recorder.hpp"

#include <pthread.h>

#include <chrono>

#include "firmware/log.hpp"
#include "firmware/pixel_handoff.hpp"

namespace ftd::firmware {

VideoRecorder::VideoRecorder(std::unique_ptr<drivers::FrameSink> sink)
    : sink_(std::move(sink)), jpegQuality_(sink_->storesJpegAt()) {
    thread_ = std::thread([this] {
        pthread_setname_np(pthread_self(), "ftd-record");
        loop();
    });
}

VideoRecorder::~VideoRecorder() { (void)close(); }

void VideoRecorder::add(cv::Mat picture, std::shared_ptr<const std::string> jpeg) {
    if (jpegQuality_ == 0) jpeg.reset();  // the sink would not take it
    if (jpeg) picture.release();          // not needed: the daemon renders into it again sooner
    queue_.push(Item{std::move(picture), std::move(jpeg)});
}

void VideoRecorder::loop() {
    while (true) {
        auto item = queue_.pop(std::chrono::milliseconds(200));
        if (!item) {
            if (queue_.closed()) return;
            continue;
        }
        Result<void> w = item->jpeg ? sink_->writeJpeg(*item->jpeg, std::chrono::nanoseconds(0))
                                    : sink_->write(item->picture, std::chrono::nanoseconds(0));
        donePixels(item->picture);  // the daemon renders into it again once it is let go
        if (!w) {
            log::warn("output.video: " + w.error().message);
            continue;
        }
        ++written_;
    }
}

Result<void> VideoRecorder::close() {
    if (closed_) return {};
    closed_ = true;
    queue_.close();  // the thread writes what is queued, then ends
    if (thread_.joinable()) thread_.join();
    return sink_->close();
}

}  // namespace ftd::firmware
