#pragma once
// BoundedQueue<T>: a FIFO between two threads that holds at most `capacity` items; pushing into a
// full queue drops the OLDEST item (and counts it), so a slow consumer sees the newest frames and
// the live path never falls behind the producer. close() wakes the consumer; pop() then drains
// what is left and returns nullopt once empty.
// Thread-safety: any number of producers and consumers. T must be movable; no call throws
// unless T's move does.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>

namespace ftd::firmware {

template <typename T>
class BoundedQueue {
  public:
    explicit BoundedQueue(std::size_t capacity) : capacity_(capacity ? capacity : 1) {}

    // Returns true when an older item had to be dropped to make room. After close() the item
    // is discarded (returns false).
    bool push(T item) {
        std::optional<T> dropped;  // destroyed outside the lock (a Frame returns its buffer)
        {
            std::lock_guard<std::mutex> lock(mutex_);
            if (closed_) return false;
            if (items_.size() >= capacity_) {
                dropped.emplace(std::move(items_.front()));
                items_.pop_front();
                ++drops_;
            }
            items_.push_back(std::move(item));
        }
        ready_.notify_one();
        return dropped.has_value();
    }

    // Waits up to `timeout` for an item; nullopt on timeout or when closed and empty.
    std::optional<T> pop(std::chrono::milliseconds timeout) {
        std::unique_lock<std::mutex> lock(mutex_);
        ready_.wait_for(lock, timeout, [&] { return closed_ || !items_.empty(); });
        if (items_.empty()) return std::nullopt;
        T item = std::move(items_.front());
        items_.pop_front();
        return item;
    }

    void close() {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            closed_ = true;
        }
        ready_.notify_all();
    }
    bool closed() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return closed_;
    }
    std::uint64_t drops() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return drops_;
    }
    std::size_t size() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return items_.size();
    }

  private:
    const std::size_t capacity_;
    mutable std::mutex mutex_;
    std::condition_variable ready_;
    std::deque<T> items_;
    bool closed_ = false;
    std::uint64_t drops_ = 0;
};

}  // namespace ftd::firmware
