#pragma once
// FaultySource: a decorator that makes any FrameSource misbehave as a broken camera would, by a
// FaultSpec (fault_spec.hpp): lost and duplicated frames, stalls, an unplug and replug, frames of
// the wrong size or with missing bytes. It exists so that the consumers' recovery paths (retry
// on Timeout, restart after Disconnected, skipping frames that fail to convert) run in tests and
// demos with the same code as on the device.
//
// Behaviour by fault:
//  - drop: the wrapped frame is released unseen; the next delivered frame's dropped() counts it
//    (its sequence number shows the gap, as with a camera);
//  - dup: the next nextFrame() returns a copy of the frame (same sequence and time stamp,
//    dropped() 0), as a driver that delivers a buffer twice;
//  - stall: nextFrame() returns Timeout until the stall is over on the clock; a call whose
//    timeout reaches past the end of the stall waits and then delivers;
//  - disconnect: the wrapped source is stopped and nextFrame() returns Disconnected until the
//    caller stops and starts it again; start() (and configure()) return Disconnected until the
//    outage is over on the clock, then start the wrapped source again;
//  - corrupt/truncate: see fault_spec.hpp.
// Waiting uses the injected clock, so a ManualClock makes every case deterministic.
// Thread-safety: see FrameSource.

#include <memory>
#include <optional>
#include <random>
#include <string>

#include "drivers/camera/clock.hpp"
#include "drivers/camera/frame_source.hpp"
#include "drivers/faults/fault_spec.hpp"

namespace ftd::drivers {

class FaultySource final : public FrameSource {
  public:
    // Requires inner and clock not null. Takes over the inner source.
    FaultySource(std::unique_ptr<FrameSource> inner, FaultSpec spec, std::shared_ptr<Clock> clock);
    ~FaultySource() override;
    FaultySource(const FaultySource &) = delete;
    FaultySource &operator=(const FaultySource &) = delete;

    std::string name() const override;  // "INNER [faults: SPEC]"
    Result<StreamFormat> configure(const SourceConfig &config) override;
    Result<void> start() override;
    void stop() noexcept override;
    Result<Frame> nextFrame(std::chrono::milliseconds timeout) override;
    bool endOfStream() const noexcept override;

    const FaultSpec &spec() const noexcept { return spec_; }
    FrameSource &inner() noexcept { return *inner_; }
    std::int64_t framesPulled() const noexcept { return pulled_; }

  private:
    bool listed(const std::vector<std::int64_t> &at, std::int64_t index) const;
    Result<Frame> deliver(Frame frame, std::int64_t index);

    std::unique_ptr<FrameSource> inner_;
    const FaultSpec spec_;
    std::shared_ptr<Clock> clock_;
    std::mt19937_64 rng_;
    std::uniform_real_distribution<double> uniform_{0.0, 1.0};
    double fps_ = 30;
    bool started_ = false;
    std::int64_t pulled_ = 0;  // index of the next frame pulled from the inner source
    std::uint64_t pendingDropped_ = 0;
    std::optional<Frame> duplicate_;
    std::vector<bool> stallFired_, disconnectFired_;
    std::optional<std::chrono::nanoseconds> stallUntil_;
    std::string stallItem_;
    bool unplugged_ = false;
    std::chrono::nanoseconds backAt_{0};
    std::string disconnectItem_;
};

}  // namespace ftd::drivers
