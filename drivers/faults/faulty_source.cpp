#include "drivers/faults/faulty_source.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace ftd::drivers {

namespace {

Error faultError(ErrorCode code, const std::string &what) {
    return makeError(code, "faults: " + what);
}

std::string msText(std::chrono::nanoseconds d) {
    return std::to_string(std::chrono::ceil<std::chrono::milliseconds>(d).count()) + " ms";
}

}  // namespace

FaultySource::FaultySource(std::unique_ptr<FrameSource> inner, FaultSpec spec,
                           std::shared_ptr<Clock> clock)
    : inner_(std::move(inner)),
      spec_(std::move(spec)),
      clock_(clock ? std::move(clock) : makeSteadyClock()),
      rng_(spec_.seed),
      stallFired_(spec_.stalls.size(), false),
      disconnectFired_(spec_.disconnects.size(), false) {}

FaultySource::~FaultySource() = default;

std::string FaultySource::name() const {
    return inner_->name() + " [faults: " + spec_.toString() + "]";
}

Result<StreamFormat> FaultySource::configure(const SourceConfig &config) {
    if (unplugged_ && clock_->now() < backAt_)
        return faultError(ErrorCode::Disconnected, "still unplugged for " +
                                                       msText(backAt_ - clock_->now()) + " (" +
                                                       disconnectItem_ + ")");
    auto r = inner_->configure(config);
    if (r && r->fps > 0) fps_ = r->fps;
    return r;
}

Result<void> FaultySource::start() {
    if (started_) return {};
    if (unplugged_) {
        const auto now = clock_->now();
        if (now < backAt_)
            return faultError(
                ErrorCode::Disconnected,
                "still unplugged for " + msText(backAt_ - now) + " (" + disconnectItem_ + ")");
        unplugged_ = false;
    }
    if (auto r = inner_->start(); !r) return r;
    started_ = true;
    return {};
}

void FaultySource::stop() noexcept {
    started_ = false;
    duplicate_.reset();
    inner_->stop();
}

bool FaultySource::endOfStream() const noexcept {
    return inner_->endOfStream();
}

bool FaultySource::listed(const std::vector<std::int64_t> &at, std::int64_t index) const {
    return std::find(at.begin(), at.end(), index) != at.end();
}

Result<Frame> FaultySource::nextFrame(std::chrono::milliseconds timeout) {
    if (unplugged_)
        return faultError(ErrorCode::Disconnected, "simulated unplug (" + disconnectItem_ +
                                                       "); stop() and start() to reconnect");
    if (!started_) return faultError(ErrorCode::InvalidArgument, "nextFrame() before start()");
    if (duplicate_) {
        Frame f = std::move(*duplicate_);
        duplicate_.reset();
        return f;
    }
    const auto deadline =
        clock_->now() + std::chrono::duration_cast<std::chrono::nanoseconds>(timeout);
    // A fast source under drop=1 would otherwise be pulled for ever within one call.
    constexpr int kMaxDropsPerCall = 1000;
    for (int drops = 0;;) {
        for (std::size_t i = 0; i < spec_.disconnects.size(); ++i) {
            const auto &d = spec_.disconnects[i];
            if (disconnectFired_[i] || pulled_ < d.afterFrames) continue;
            disconnectFired_[i] = true;
            const auto away = d.backAfterFrames >= 0
                                  ? std::chrono::nanoseconds(std::llround(
                                        static_cast<double>(d.backAfterFrames) * 1e9 / fps_))
                                  : std::chrono::nanoseconds(d.backAfter);
            unplugged_ = true;
            backAt_ = clock_->now() + away;
            FaultSpec one;
            one.disconnects = {d};
            disconnectItem_ = one.toString();
            started_ = false;
            duplicate_.reset();
            inner_->stop();
            return faultError(ErrorCode::Disconnected,
                              "simulated unplug (" + disconnectItem_ + ")");
        }
        for (std::size_t i = 0; i < spec_.stalls.size(); ++i) {
            const auto &s = spec_.stalls[i];
            if (stallFired_[i] || pulled_ < s.atFrame) continue;
            stallFired_[i] = true;
            stallUntil_ = clock_->now() + std::chrono::nanoseconds(s.duration);
            FaultSpec one;
            one.stalls = {s};
            stallItem_ = one.toString();
        }
        if (stallUntil_) {
            if (*stallUntil_ > deadline) {
                clock_->sleepUntil(deadline);
                return faultError(ErrorCode::Timeout, "stalled for another " +
                                                          msText(*stallUntil_ - clock_->now()) +
                                                          " (" + stallItem_ + ")");
            }
            clock_->sleepUntil(*stallUntil_);
            stallUntil_.reset();
        }
        const auto left = std::max(std::chrono::nanoseconds(0), deadline - clock_->now());
        auto f = inner_->nextFrame(std::chrono::ceil<std::chrono::milliseconds>(left));
        if (!f) return f;
        const std::int64_t index = pulled_++;
        // Both draws happen for every frame so that one probability does not shift the other's
        // random sequence.
        const double dropDraw = uniform_(rng_);
        const double dupDraw = uniform_(rng_);
        if (listed(spec_.dropAt, index) || dropDraw < spec_.dropProbability) {
            pendingDropped_ += 1 + f->dropped();
            if (++drops >= kMaxDropsPerCall || clock_->now() >= deadline)
                return faultError(
                    ErrorCode::Timeout,
                    "every frame within " + std::to_string(timeout.count()) + " ms was dropped");
            continue;  // the frame is released here, unseen
        }
        auto out = deliver(std::move(*f), index);
        if (out && (listed(spec_.duplicateAt, index) || dupDraw < spec_.duplicateProbability)) {
            Frame copy = out->clone();
            copy.setDropped(0);
            duplicate_ = std::move(copy);
        }
        return out;
    }
}

Result<Frame> FaultySource::deliver(Frame frame, std::int64_t index) {
    frame.setDropped(frame.dropped() + pendingDropped_);
    pendingDropped_ = 0;
    if (listed(spec_.corruptAt, index)) {
        auto bgr = frame.bgr();
        if (bgr && bgr->cols >= 2 && bgr->rows >= 2) {
            const cv::Mat half = (*bgr)(cv::Rect(0, 0, bgr->cols / 2, bgr->rows / 2)).clone();
            Frame bad = Frame::fromMat(half, frame.sequence(), frame.timestamp());
            bad.setDropped(frame.dropped());
            return bad;
        }
    }
    if (listed(spec_.truncateAt, index) && frame.data() != nullptr) {
        FrameInfo info = frame.info();
        const std::uint8_t *p = frame.data();
        std::vector<std::uint8_t> bytes(p, p + info.bytesUsed / 2);
        return Frame::fromBytes(info, std::move(bytes));
    }
    return frame;
}

}  // namespace ftd::drivers
