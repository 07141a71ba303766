#include "drivers/camera/clock.hpp"

#include <thread>

namespace ftd::drivers {

std::chrono::nanoseconds SteadyClock::now() const {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::steady_clock::now().time_since_epoch());
}

void SteadyClock::sleepUntil(std::chrono::nanoseconds deadline) {
    std::this_thread::sleep_until(std::chrono::steady_clock::time_point(
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(deadline)));
}

std::shared_ptr<Clock> makeSteadyClock() {
    return std::make_shared<SteadyClock>();
}

std::chrono::nanoseconds ManualClock::now() const {
    std::lock_guard lock(mutex_);
    return now_;
}

void ManualClock::sleepUntil(std::chrono::nanoseconds deadline) {
    std::lock_guard lock(mutex_);
    if (deadline > now_) {
        now_ = deadline;
        ++sleeps_;
    }
}

void ManualClock::advance(std::chrono::nanoseconds by) {
    std::lock_guard lock(mutex_);
    if (by.count() > 0) now_ += by;
}

int ManualClock::sleepCount() const {
    std::lock_guard lock(mutex_);
    return sleeps_;
}

}  // namespace ftd::drivers
