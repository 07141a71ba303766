#pragma once
// Metrics: the daemon's counters, per-stage timings and current state, written by the pipeline
// threads and read by the HTTP server (/metrics in Prometheus text format, /status.json for the
// page) and the periodic log line.
// Thread-safety: every member function may be called from any thread (atomics and one mutex).

#include <array>
#include <atomic>
#include <chrono>
#include <deque>
#include <cstdint>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "core/mpeg4/faps.hpp"
#include "firmware/device_state.hpp"

namespace ftd::firmware {

enum class Stage { Capture, Track, Render, Output, EndToEnd, kCount };
const char *toString(Stage stage);

class Metrics {
  public:
    // Counters.
    std::atomic<std::uint64_t> framesCaptured{0};    // frames (or UDP FAP packets) delivered
    std::atomic<std::uint64_t> framesSourceDropped{0};  // sequence gaps reported by the source
    std::atomic<std::uint64_t> framesQueueDropped{0};   // camera frames dropped by the full capture queue
    std::atomic<std::uint64_t> avatarFramesDropped{0};  // avatar frames dropped by the full output queue
    // Frames tracked (or FAP packets, idle renders) never rendered: dropped by the full render
    // queue, as a render slower than the tracker makes it.
    std::atomic<std::uint64_t> renderJobsDropped{0};
    std::atomic<std::uint64_t> framesProcessed{0};  // tracked (or FAP packets taken), then sent to render
    std::atomic<std::uint64_t> framesOutput{0};
    std::atomic<std::uint64_t> badFrames{0};  // not used: not convertible, wrong size, tracker error
    std::atomic<std::uint64_t> framesWrongSize{0};  // of badFrames: not the stream's size
    std::atomic<std::uint64_t> framesDuplicate{0};  // delivered twice by the source (skipped)
    std::atomic<std::uint64_t> fapPacketsIgnored{0};  // UDP FAP datagrams malformed or late
    std::atomic<std::uint64_t> fapsClamped{0};  // tracker FAP values outside their plausible range
    std::atomic<std::uint64_t> sourceLosses{0};       // times the source stalled or went away
    std::atomic<std::uint64_t> reconnects{0};
    std::atomic<std::uint64_t> reloads{0};
    std::atomic<std::uint64_t> reloadFailures{0};
    std::atomic<std::uint64_t> httpRequests{0};
    std::atomic<std::uint64_t> httpRejected{0};       // refused: too many clients, bad request
    std::atomic<int> streamClients{0};
    std::atomic<std::uint64_t> streamFramesSent{0};  // JPEG parts sent to MJPEG viewers
    // avatar pictures JPEG-encoded, once each for the viewers and an MJPEG video alike
    std::atomic<std::uint64_t> pageJpegsEncoded{0};
    std::atomic<std::uint64_t> videoFramesDropped{0};
    // Of those JPEGs: their tiles, and the tiles encoded afresh (the rest had not changed).
    std::atomic<std::uint64_t> jpegTiles{0}, jpegTilesEncoded{0};  // dropped by output.video's full queue (a slow disk)

    void setState(DeviceState state);
    // Sets `state` only if the state is still `expected` (else `expected` becomes the current
    // one and false is returned): for a change that must not overwrite another thread's.
    bool changeState(DeviceState &expected, DeviceState state);
    DeviceState state() const { return state_.load(); }
    std::uint64_t stateChanges() const { return stateChanges_.load(); }

    // Adds one sample (seconds) to a stage's running statistics.
    void addTiming(Stage stage, double seconds);
    // Adds the CPU time (seconds, the calling thread's clock) one frame spent in a stage: the
    // wall-clock timings above also count the time the thread waited for a core, which on a
    // shared machine says more about the neighbours than about the stage.
    void addCpu(Stage stage, double seconds);
    // The p-quantile (0..1) of a stage's last kWindow samples (seconds); NaN before the first.
    static constexpr std::size_t kWindow = 4096;
    double percentile(Stage stage, double p) const;
    void setFaps(const mpeg4::FapVector &faps);
    // One avatar frame output at `now` (seconds on any clock that only moves forward; without an
    // argument, seconds since this Metrics was made: what the daemon uses).
    void tickOutput(double now);
    void tickOutput();

    // Upper bounds (seconds) of the per-stage latency histogram (/metrics
    // ftd_stage_seconds_bucket), fine around a 25-30 fps frame period, so that a scraper (the
    // soak, scripts/soak.sh) can take percentiles over any window from two scrapes.
    static constexpr std::array<double, 14> kBuckets = {0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.075,
                                                        0.1,   0.15, 0.2,  0.3,  0.5,  1.0,  2.5};
    struct StageStats {
        std::uint64_t count = 0;
        double sum = 0.0, last = 0.0, max = 0.0, ewma = 0.0;
        // Samples <= kBuckets[i] (not cumulative); the last one counts those above every bound.
        std::array<std::uint64_t, kBuckets.size() + 1> buckets{};
        double cpu = 0.0;  // sum of addCpu() samples
    };
    StageStats stage(Stage stage) const;
    // Avatar frames output per second: the frames of the last kFpsWindowSeconds before `now`
    // over that window (over the time since the first frame while shorter), so a stall shows as
    // a falling rate within the window, and uneven frame intervals do not inflate it (an average
    // of 1/interval read 26-82 while frames grew at 23-25/s). outputFps() is at the present.
    static constexpr double kFpsWindowSeconds = 2.0;
    double outputFps(double now) const;
    double outputFps() const;
    // What the page shows about the device besides the counters (source, model, target...):
    // "about" in statusJson(), with the uptime.
    void setAbout(std::vector<std::pair<std::string, std::string>> about);
    double uptimeSeconds() const;
    mpeg4::FapVector faps() const;

    std::string prometheus() const;  // the /metrics body
    std::string statusJson() const;  // the /status.json body for the page

  private:
    std::atomic<DeviceState> state_{DeviceState::Starting};
    std::atomic<std::uint64_t> stateChanges_{0};
    mutable std::mutex mutex_;
    std::array<StageStats, static_cast<std::size_t>(Stage::kCount)> stages_{};
    // The last kWindow samples of each stage (a ring, written at count % kWindow).
    std::array<std::vector<double>, static_cast<std::size_t>(Stage::kCount)> window_{};
    mpeg4::FapVector faps_{};
    std::deque<double> ticks_;  // output times within the fps window
    double firstTick_ = -1.0;
    std::vector<std::pair<std::string, std::string>> about_;
    const std::chrono::steady_clock::time_point origin_ = std::chrono::steady_clock::now();
};

}  // namespace ftd::firmware
