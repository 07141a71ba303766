#pragma once
// Clock: the time base of real-time replay and of fault injection (stalls, disconnects), made
// injectable so that tests run on a ManualClock and never depend on how fast the machine is.
// Times are nanoseconds on a monotonic clock with an unspecified epoch (CLOCK_MONOTONIC for
// SteadyClock, which is also what V4L2 and libcamera stamp frames with).

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>

namespace ftd::drivers {

class Clock {
  public:
    virtual ~Clock() = default;
    virtual std::chrono::nanoseconds now() const = 0;
    // Returns at or after `deadline` (at once when it has passed).
    virtual void sleepUntil(std::chrono::nanoseconds deadline) = 0;
};

// std::chrono::steady_clock. Thread-safe.
class SteadyClock final : public Clock {
  public:
    std::chrono::nanoseconds now() const override;
    void sleepUntil(std::chrono::nanoseconds deadline) override;
};

std::shared_ptr<Clock> makeSteadyClock();

// A clock that moves only when told: advance() by the test, or sleepUntil(), which jumps to the
// deadline at once instead of waiting. Thread-safe.
class ManualClock final : public Clock {
  public:
    explicit ManualClock(std::chrono::nanoseconds start = std::chrono::seconds(1000))
        : now_(start) {}
    std::chrono::nanoseconds now() const override;
    void sleepUntil(std::chrono::nanoseconds deadline) override;
    void advance(std::chrono::nanoseconds by);
    int sleepCount() const;  // calls of sleepUntil() that moved time forward

  private:
    mutable std::mutex mutex_;
    std::chrono::nanoseconds now_;
    int sleeps_ = 0;
};

}  // namespace ftd::drivers
