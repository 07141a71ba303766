#include "firmware/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "common/version/version.hpp"
#include "core/mpeg4/fap_table.hpp"

namespace ftd::firmware {

const char *toString(Stage stage) {
    switch (stage) {
    case Stage::Capture: return "capture";
    case Stage::Track: return "track";
    case Stage::Render: return "render";
    case Stage::Output: return "output";
    case Stage::EndToEnd: return "end_to_end";
    case Stage::kCount: break;
    }
    return "?";
}

void Metrics::setState(DeviceState state) {
    if (state_.exchange(state) != state) ++stateChanges_;
}

bool Metrics::changeState(DeviceState &expected, DeviceState state) {
    if (!state_.compare_exchange_strong(expected, state)) return false;
    if (expected != state) ++stateChanges_;
    return true;
}

void Metrics::addTiming(Stage stage, double seconds) {
    std::lock_guard<std::mutex> lock(mutex_);
    StageStats &s = stages_[static_cast<std::size_t>(stage)];
    s.ewma = s.count == 0 ? seconds : 0.95 * s.ewma + 0.05 * seconds;
    ++s.count;
    s.sum += seconds;
    s.last = seconds;
    s.max = std::max(s.max, seconds);
    const auto bound = std::lower_bound(kBuckets.begin(), kBuckets.end(), seconds);
    ++s.buckets[static_cast<std::size_t>(bound - kBuckets.begin())];
    std::vector<double> &w = window_[static_cast<std::size_t>(stage)];
    if (w.size() < kWindow) {
        w.push_back(seconds);
    } else {
        w[(s.count - 1) % kWindow] = seconds;
    }
}

void Metrics::addCpu(Stage stage, double seconds) {
    std::lock_guard<std::mutex> lock(mutex_);
    stages_[static_cast<std::size_t>(stage)].cpu += seconds;
}

double Metrics::percentile(Stage stage, double p) const {
    std::vector<double> w;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        w = window_[static_cast<std::size_t>(stage)];
    }
    if (w.empty()) return std::nan("");
    const auto k = static_cast<std::size_t>(std::clamp(p, 0.0, 1.0) * static_cast<double>(w.size() - 1) + 0.5);
    std::nth_element(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(k), w.end());
    return w[k];
}

void Metrics::setFaps(const mpeg4::FapVector &faps) {
    std::lock_guard<std::mutex> lock(mutex_);
    faps_ = faps;
}

void Metrics::tickOutput(double now) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (firstTick_ < 0) firstTick_ = now;
    ticks_.push_back(now);
    while (!ticks_.empty() && ticks_.front() <= now - kFpsWindowSeconds) ticks_.pop_front();
}

void Metrics::tickOutput() { tickOutput(uptimeSeconds()); }

double Metrics::uptimeSeconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - origin_).count();
}

void Metrics::setAbout(std::vector<std::pair<std::string, std::string>> about) {
    std::lock_guard<std::mutex> lock(mutex_);
    about_ = std::move(about);
}

Metrics::StageStats Metrics::stage(Stage stage) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return stages_[static_cast<std::size_t>(stage)];
}

double Metrics::outputFps(double now) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (firstTick_ < 0) return 0.0;
    const auto inWindow = std::count_if(ticks_.begin(), ticks_.end(), [&](double t) {
        return t > now - kFpsWindowSeconds && t <= now;
    });
    // Before a whole window has passed, the time since the first frame (plus one frame interval
    // at the measured rate, so that n frames from t=0 read n per their span, not n per 0 s).
    double span = kFpsWindowSeconds;
    if (now - firstTick_ < kFpsWindowSeconds) {
        if (inWindow < 2) return 0.0;
        span = (now - firstTick_) * inWindow / (inWindow - 1.0);
    }
    return span > 0 ? inWindow / span : 0.0;
}

double Metrics::outputFps() const { return outputFps(uptimeSeconds()); }

mpeg4::FapVector Metrics::faps() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return faps_;
}

namespace {

// The process_* metrics Prometheus' own clients export, from /proc/self (Linux): a scraper's
// dashboards and alerts for "memory grows", "fds leak", "CPU pegged" work unchanged.
void processMetrics(std::ostringstream &o) {
    const long tick = ::sysconf(_SC_CLK_TCK), page = ::sysconf(_SC_PAGESIZE);
    std::ifstream stat("/proc/self/stat");
    std::string line;
    if (std::getline(stat, line) && line.rfind(')') != std::string::npos) {
        // Fields after the command name, which is in parentheses and may hold spaces.
        std::istringstream f(line.substr(line.rfind(')') + 2));
        std::vector<std::string> v;
        for (std::string x; f >> x;) v.push_back(x);
        // v[0] is field 3 (state): utime 14, stime 15, threads 20, starttime 22, rss 24.
        if (v.size() > 21 && tick > 0) {
            const double cpu = (std::stod(v[11]) + std::stod(v[12])) / static_cast<double>(tick);
            double boot = 0;
            std::ifstream s("/proc/stat");
            for (std::string l; std::getline(s, l);) {
                if (l.rfind("btime ", 0) == 0) boot = std::stod(l.substr(6));
            }
            o << "# HELP process_cpu_seconds_total User and system CPU time spent, seconds.\n"
                 "# TYPE process_cpu_seconds_total counter\nprocess_cpu_seconds_total " << cpu << "\n"
              << "# HELP process_resident_memory_bytes Resident memory size, bytes.\n"
                 "# TYPE process_resident_memory_bytes gauge\nprocess_resident_memory_bytes " << std::fixed
              << std::stod(v[21]) * static_cast<double>(page) << std::defaultfloat << "\n"
              << "# HELP process_threads Threads of the process.\n# TYPE process_threads gauge\nprocess_threads "
              << v[17] << "\n"
              << "# HELP process_start_time_seconds Start time since the Unix epoch, seconds.\n"
                 "# TYPE process_start_time_seconds gauge\nprocess_start_time_seconds " << std::fixed
              << boot + std::stod(v[19]) / static_cast<double>(tick) << std::defaultfloat << "\n";
        }
    }
    std::error_code ec;
    long fds = 0;
    for (std::filesystem::directory_iterator it("/proc/self/fd", ec), end; !ec && it != end; it.increment(ec)) ++fds;
    o << "# HELP process_open_fds Open file descriptors.\n# TYPE process_open_fds gauge\nprocess_open_fds " << fds
      << "\n";
}

}  // namespace

std::string Metrics::prometheus() const {
    std::ostringstream o;
    processMetrics(o);
    o << "# HELP ftd_build_info The running ftd-puppet's version (always 1).\n"
         "# TYPE ftd_build_info gauge\nftd_build_info{version=\"" << ftd::version() << "\"} 1\n";
    auto counter = [&](const char *name, const char *help, std::uint64_t v) {
        o << "# HELP ftd_" << name << " " << help << "\n# TYPE ftd_" << name << " counter\nftd_"
          << name << " " << v << "\n";
    };
    counter("frames_captured_total", "Frames (or UDP FAP packets) delivered by the source.",
            framesCaptured);
    counter("frames_source_dropped_total", "Frames the source lost (sequence gaps).",
            framesSourceDropped);
    counter("frames_queue_dropped_total", "Camera frames dropped by the full capture queue (oldest first).",
            framesQueueDropped);
    counter("avatar_frames_dropped_total", "Avatar frames dropped by the full output queue (oldest first).",
            avatarFramesDropped);
    counter("render_jobs_dropped_total",
            "Frames tracked but not rendered: dropped by the full render queue (oldest first).",
            renderJobsDropped);
    counter("frames_processed_total", "Frames tracked (or FAP packets taken) and handed to the render thread.",
            framesProcessed);
    counter("frames_output_total", "Avatar frames sent to the outputs.", framesOutput);
    counter("bad_frames_total", "Frames not used: undecodable, of the wrong size, or failed tracking.",
            badFrames);
    counter("frames_wrong_size_total", "Frames rejected for not being the stream's size (in bad_frames_total too).",
            framesWrongSize);
    counter("frames_duplicate_total", "Frames the source delivered twice (skipped, not counted as captured).",
            framesDuplicate);
    counter("fap_packets_ignored_total", "UDP FAP datagrams refused: malformed or out of order.",
            fapPacketsIgnored);
    counter("faps_clamped_total",
            "FAP values the tracker measured outside their MPEG-4 direction or plausible range, clamped.",
            fapsClamped);
    counter("source_losses_total", "Times the source stalled or went away.", sourceLosses);
    counter("source_reconnects_total", "Successful reconnections of the source.", reconnects);
    counter("config_reloads_total", "Successful SIGHUP reloads.", reloads);
    counter("config_reload_failures_total", "Rejected SIGHUP reloads.", reloadFailures);
    counter("http_requests_total", "HTTP requests served.", httpRequests);
    counter("http_rejected_total", "HTTP requests or connections refused.", httpRejected);
    counter("stream_frames_sent_total", "JPEG parts sent to MJPEG viewers.", streamFramesSent);
    counter("page_jpegs_encoded_total",
            "Avatar pictures JPEG-encoded (once each, for the MJPEG viewers while one is connected and an MJPEG "
            "output.video of the same quality).",
            pageJpegsEncoded);
    counter("avatar_jpeg_tiles_total", "Tiles of the avatar's JPEGs (JpegEncoder).", jpegTiles);
    counter("avatar_jpeg_tiles_encoded_total", "Tiles of the avatar's JPEGs encoded afresh (the others had not changed).",
            jpegTilesEncoded);
    counter("video_frames_dropped_total", "Avatar frames output.video dropped: its queue was full (a slow disk).",
            videoFramesDropped);
    counter("state_changes_total", "Device state changes.", stateChanges());
    o << "# HELP ftd_stream_clients MJPEG viewers connected.\n# TYPE ftd_stream_clients gauge\n"
      << "ftd_stream_clients " << streamClients.load() << "\n";
    o << "# HELP ftd_output_fps Avatar frames per second.\n# TYPE ftd_output_fps gauge\n"
      << "ftd_output_fps " << outputFps() << "\n";
    o << "# HELP ftd_state The device state (1 for the current one).\n# TYPE ftd_state gauge\n";
    const DeviceState now = state();
    for (DeviceState s : {DeviceState::Starting, DeviceState::Waiting, DeviceState::Calibrating,
                          DeviceState::Driving, DeviceState::FaceLost, DeviceState::SourceLost,
                          DeviceState::Stopping}) {
        o << "ftd_state{state=\"" << toString(s) << "\"} " << (s == now ? 1 : 0) << "\n";
    }
    o << "# HELP ftd_stage_seconds Time per frame in each stage (end_to_end: capture time "
         "stamp to output).\n# TYPE ftd_stage_seconds histogram\n";
    for (std::size_t i = 0; i < static_cast<std::size_t>(Stage::kCount); ++i) {
        const StageStats s = stage(static_cast<Stage>(i));
        const char *n = toString(static_cast<Stage>(i));
        std::uint64_t cumulative = 0;
        for (std::size_t b = 0; b < s.buckets.size(); ++b) {
            cumulative += s.buckets[b];
            o << "ftd_stage_seconds_bucket{stage=\"" << n << "\",le=\"";
            if (b < kBuckets.size()) {
                o << kBuckets[b];
            } else {
                o << "+Inf";
            }
            o << "\"} " << cumulative << "\n";
        }
        o << "ftd_stage_seconds_sum{stage=\"" << n << "\"} " << s.sum << "\n"
          << "ftd_stage_seconds_count{stage=\"" << n << "\"} " << s.count << "\n";
    }
    o << "# HELP ftd_stage_seconds_max Slowest frame in each stage.\n"
         "# TYPE ftd_stage_seconds_max gauge\n";
    for (std::size_t i = 0; i < static_cast<std::size_t>(Stage::kCount); ++i) {
        o << "ftd_stage_seconds_max{stage=\"" << toString(static_cast<Stage>(i)) << "\"} "
          << stage(static_cast<Stage>(i)).max << "\n";
    }
    return o.str();
}

std::string Metrics::statusJson() const {
    nlohmann::json j;
    j["version"] = ftd::version();
    j["state"] = toString(state());
    j["fps"] = outputFps();
    j["latency_ms"] = stage(Stage::EndToEnd).ewma * 1e3;
    j["frames"] = {{"captured", framesCaptured.load()},
                   {"processed", framesProcessed.load()},
                   {"output", framesOutput.load()},
                   {"dropped", framesQueueDropped.load() + framesSourceDropped.load() + renderJobsDropped.load()}};
    nlohmann::json timings;
    for (std::size_t i = 0; i < static_cast<std::size_t>(Stage::kCount); ++i) {
        timings[toString(static_cast<Stage>(i))] = stage(static_cast<Stage>(i)).ewma * 1e3;
    }
    j["stage_ms"] = timings;
    j["viewers"] = streamClients.load();
    nlohmann::json faps = nlohmann::json::array();
    const mpeg4::FapVector f = this->faps();
    for (std::size_t i = 0; i < f.size(); ++i) {
        faps.push_back({{"id", mpeg4::kProductFaps[i]},
                        {"name", std::string(mpeg4::fapInfo(mpeg4::kProductFaps[i]).name)},
                        {"value", f[i]}});
    }
    j["faps"] = faps;
    nlohmann::json about = nlohmann::json::object();
    {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const auto &[k, v] : about_) about[k] = v;
    }
    about["uptime_s"] = uptimeSeconds();
    j["about"] = about;
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace ftd::firmware
