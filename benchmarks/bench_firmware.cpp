// ftd_bench_firmware: the whole daemon pipeline (replay -> tracker -> FTD synthesis of the Mona
// Lisa -> JPEG for a viewer of /stream.mjpg, and the video sink) on a 640x480 replay of cap13
// (upscaled), live at 30 fps (realtime=1): per-frame cost of each stage (wall and thread CPU
// time), CPU per thread, latency from the frame's capture stamp to the end of the output stage
// (mean, p50, p99, max), frames dropped, the share of one core the daemon used (the process but
// the benchmark's own viewer clients and probes, which stand for browsers and an operator
// elsewhere; the whole process's is printed too), the peak RSS,
// and the time a /healthz request takes read to the end of its connection while the pipeline
// runs. CPU times are the kernel's per-thread accounting (getrusage, CLOCK_THREAD_CPUTIME_ID,
// /proc/self/task): unlike wall-clock stage times they do not grow when the machine is busy.
// (An as-fast-as-possible replay says little here: decoding outruns the pipeline, the queues
// drop nearly every frame and the tracker mostly searches.)
// A program printing figures (each a whole-run measurement), like ftd_bench_track.
// Usage: ftd_bench_firmware --model M.ftd [--target IMAGE] [--frames N] [--viewers N]
//        [--camera yuyv|mjpeg] [--video SPEC|none]
#include <dirent.h>
#include <pthread.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "firmware/daemon.hpp"
#include "firmware/renderer.hpp"
#include "tests/firmware/http_client.hpp"
#include "common/cli/cli.hpp"

using namespace ftd;
using namespace ftd::firmware;

namespace {

double cpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

// CPU seconds of each live thread of this process, by tid, with its name.
struct ThreadCpu {
    std::string name;
    double seconds = 0;
};
void sampleThreads(std::map<int, ThreadCpu> &seen) {
    DIR *dir = opendir("/proc/self/task");
    if (!dir) return;
    const double tick = static_cast<double>(sysconf(_SC_CLK_TCK));
    while (dirent *e = readdir(dir)) {
        if (e->d_name[0] == '.') continue;
        std::ifstream in(std::string("/proc/self/task/") + e->d_name + "/stat");
        std::string line;
        if (!std::getline(in, line)) continue;
        // pid (comm) state ppid ... utime is field 14, stime 15; comm may hold spaces.
        const auto open = line.find('('), close = line.rfind(')');
        if (open == std::string::npos || close == std::string::npos) continue;
        std::istringstream rest(line.substr(close + 2));
        std::string field;
        double utime = 0, stime = 0;
        for (int k = 3; k <= 15 && rest >> field; ++k) {
            if (k == 14) utime = std::stod(field);
            if (k == 15) stime = std::stod(field);
        }
        ThreadCpu &t = seen[std::atoi(e->d_name)];
        t.name = line.substr(open + 1, close - open - 1);
        t.seconds = std::max(t.seconds, (utime + stime) / tick);
    }
    closedir(dir);
}

double threadCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// A viewer of /stream.mjpg: reads the stream as fast as it comes, counting the JPEG parts. It
// stands for a browser on another machine, so its own CPU (the reads) is kept apart from the
// daemon's: `cpu` holds it once the thread has ended.
struct Viewer {
    std::atomic<bool> stop{false};
    std::atomic<long> parts{0};
    std::atomic<double> cpu{0.0};
    std::thread thread;
    void start(int port) {
        thread = std::thread([this, port] {
            pthread_setname_np(pthread_self(), "bench-viewer");
            struct Clock {
                std::atomic<double> &out;
                ~Clock() { out = threadCpuSeconds(); }
            } clock{cpu};
            const int fd = ftd::testing::connectLocal(port);
            if (fd < 0) return;
            const std::string req = "GET /stream.mjpg HTTP/1.1\r\nHost: x\r\n\r\n";
            ::send(fd, req.data(), req.size(), MSG_NOSIGNAL);
            std::string tail;
            char buf[65536];
            while (!stop) {
                const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
                if (n <= 0) break;
                tail.append(buf, static_cast<std::size_t>(n));
                for (auto p = tail.find("image/jpeg"); p != std::string::npos; p = tail.find("image/jpeg", p + 1)) ++parts;
                tail.erase(0, tail.size() > 16 ? tail.size() - 16 : 0);
            }
            ::close(fd);
        });
    }
    void join() {
        stop = true;
        if (thread.joinable()) thread.join();
    }
};

struct Run {
    double wall = 0, cpu = 0;
    Metrics::StageStats track, render, output, e2e;
    double p50 = 0, p90 = 0, p99 = 0;
    std::uint64_t captured = 0, processed = 0, dropped = 0, output_ = 0, sent = 0, encoded = 0, videoDropped = 0;
    std::uint64_t notRendered = 0;  // tracked, then dropped by the full render queue
    std::uint64_t tiles = 0, tilesEncoded = 0;
    double benchCpu = 0;  // the benchmark's own client threads: viewers, probes, sampling
    std::map<std::string, double> threads;  // CPU seconds by thread name
    std::vector<double> healthz;  // seconds per /healthz request, read to EOF
};

Result<Run> runOnce(const Config &c, int viewers) {
    auto d = Daemon::create(c, makeRenderer);
    if (!d) return d.error();
    std::map<int, ThreadCpu> before, during;
    sampleThreads(before);
    const double cpu0 = cpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    (*d)->start();
    std::vector<std::unique_ptr<Viewer>> watching;
    for (int i = 0; i < viewers; ++i) {
        watching.push_back(std::make_unique<Viewer>());
        watching.back()->start((*d)->httpPort());
    }
    Run r;
    const double main0 = threadCpuSeconds();
    while (!(*d)->finished()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        sampleThreads(during);
        // What an operator's probe sees while the pipeline runs: /healthz read to the end of the
        // connection (the server used to end it only at its accept loop's next 1 s wake-up).
        const auto h0 = std::chrono::steady_clock::now();
        const std::string reply = ftd::testing::httpGet((*d)->httpPort(), "/healthz");
        if (reply.rfind("HTTP/1.1 200", 0) == 0) {
            r.healthz.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - h0).count());
        }
    }
    sampleThreads(during);
    r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (auto &v : watching) v->join();
    r.cpu = cpuSeconds() - cpu0;
    r.benchCpu = threadCpuSeconds() - main0;
    for (const auto &v : watching) r.benchCpu += v->cpu;
    for (const auto &[tid, t] : during) {
        const auto b = before.find(tid);
        r.threads[t.name] += t.seconds - (b == before.end() ? 0.0 : b->second.seconds);
    }
    Metrics &m = (*d)->metrics();
    r.track = m.stage(Stage::Track);
    r.render = m.stage(Stage::Render);
    r.output = m.stage(Stage::Output);
    r.e2e = m.stage(Stage::EndToEnd);
    r.p50 = m.percentile(Stage::EndToEnd, 0.5);
    r.p90 = m.percentile(Stage::EndToEnd, 0.9);
    r.p99 = m.percentile(Stage::EndToEnd, 0.99);
    r.output_ = m.framesOutput;
    r.sent = m.streamFramesSent;
    r.encoded = m.pageJpegsEncoded;
    r.videoDropped = m.videoFramesDropped;
    r.tiles = m.jpegTiles;
    r.tilesEncoded = m.jpegTilesEncoded;
    r.captured = m.framesCaptured;
    r.processed = m.framesProcessed;
    r.dropped = m.framesQueueDropped + m.framesSourceDropped;
    r.notRendered = m.renderJobsDropped;
    if (auto s = (*d)->stop(); !s) return s.error();
    return r;
}

double mean(const Metrics::StageStats &s) { return s.count ? s.sum / static_cast<double>(s.count) : 0; }

}  // namespace

int main(int argc, char **argv) {
    cli::Parser args("ftd_bench_firmware", "--model M.ftd [options]",
                     "End-to-end cost, latency, CPU share and peak RSS of the ftd-puppet pipeline.");
    args.option("model", "M.ftd", "the FTD model");
    args.option("target", "IMAGE", "the portrait", FTD_DATA_DIR "/joconde.jpg");
    args.option("frames", "N", "frames of cap13 to replay", "300");
    args.option("viewers", "N", "clients reading /stream.mjpg", "1");
    args.option("camera", "yuyv|mjpeg",
                "what the replayed camera hands over: uncompressed frames (a UVC camera's YUYV, "
                "which drivers/v4l2 prefers at 640x480 30 fps: converting it costs ~0.2 ms) or "
                "MJPEG (decoded on the capture thread, ~1.3 ms a frame here)",
                "yuyv");
    args.option("video", "SPEC|none", "output.video (the video sink)",
                "video:/tmp/ftd_bench_firmware_avatar.avi");
    int code = 0;
    if (!args.parse(argc, argv, code)) return code;
    if (!args.has("model")) {
        std::cerr << "ftd_bench_firmware: --model is required\n";
        return 2;
    }
    const long frames = args.getInt("frames", 30, 765);
    const int viewers = static_cast<int>(args.getInt("viewers", 0, 8));
    const std::string camera = args.get("camera");
    if (camera != "yuyv" && camera != "mjpeg") {
        std::cerr << "ftd_bench_firmware: --camera must be yuyv or mjpeg, not '" << camera << "'\n";
        return 2;
    }
    const std::string clip = "/tmp/ftd_bench_firmware_640x480_" + camera + ".avi";
    {
        cv::VideoCapture in(FTD_DATA_DIR "/cap13_edit2.mp4");
        // I420: raw YUV 4:2:0 frames, which FFmpeg only copies and converts, as the V4L2 driver
        // converts a camera's YUYV (drivers/camera/convert.cpp).
        const int fourcc = camera == "mjpeg" ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G')
                                             : cv::VideoWriter::fourcc('I', '4', '2', '0');
        cv::VideoWriter out(clip, cv::CAP_FFMPEG, fourcc, 30.0, cv::Size(640, 480));
        if (!out.isOpened()) {
            std::cerr << "ftd_bench_firmware: cannot write " << clip << "\n";
            return 1;
        }
        cv::Mat f, big;
        for (long k = 0; k < frames && in.read(f); ++k) {
            cv::resize(f, big, cv::Size(640, 480), 0, 0, cv::INTER_LINEAR);
            out.write(big);
        }
    }
    Config c;
    c.tracker.landmarks = FTD_DLIB_LANDMARKS;
    c.avatar.model = args.get("model");
    c.avatar.target = args.get("target");
    c.http.port = 0;  // JPEG encoding for the page is part of the output stage
    if (args.get("video") != "none") c.output.video = args.get("video");
    c.output.videoFps = 30.0;
    std::printf("clip: cap13, %ld frames upscaled to 640x480, 30 fps, replayed as a %s camera; "
                "avatar: %s (max width %d); %d viewer(s) of /stream.mjpg; video sink: %s\n",
                frames, camera == "mjpeg" ? "MJPEG" : "YUYV (uncompressed)", c.avatar.target.c_str(), c.avatar.maxWidth, viewers,
                c.output.video.empty() ? "off" : c.output.video.c_str());

    c.source.uri = "replay:" + clip + "?realtime=1";
    auto live = runOnce(c, viewers);
    if (!live) {
        std::cerr << live.error().message << "\n";
        return 1;
    }
    std::printf("live at 30 fps: %llu captured, %llu processed, %llu dropped in %.2f s (and %llu processed "
                "but not rendered: the render queue's drops)\n",
                static_cast<unsigned long long>(live->captured),
                static_cast<unsigned long long>(live->processed),
                static_cast<unsigned long long>(live->dropped), live->wall,
                static_cast<unsigned long long>(live->notRendered));
    std::printf("  per frame (wall): track %.2f ms, render (FTD) %.2f ms, output (JPEG, viewers, recorder's queue) "
                "%.2f ms; total %.2f ms (max track %.1f, render %.1f)\n",
                mean(live->track) * 1e3, mean(live->render) * 1e3, mean(live->output) * 1e3,
                (mean(live->track) + mean(live->render) + mean(live->output)) * 1e3,
                live->track.max * 1e3, live->render.max * 1e3);
    auto cpuMs = [](const Metrics::StageStats &s) { return s.count ? 1e3 * s.cpu / static_cast<double>(s.count) : 0.0; };
    auto share = [&](double seconds) { return 100.0 * seconds / live->wall; };
    std::printf("  per frame (thread CPU): track %.2f ms, render %.2f ms, output %.2f ms\n",
                cpuMs(live->track), cpuMs(live->render), cpuMs(live->output));
    std::printf("  CPU share per stage (%% of one core): track %.1f%%, render %.1f%%, output %.1f%%\n",
                share(live->track.cpu), share(live->render.cpu), share(live->output.cpu));
    std::printf("  CPU per thread (%% of one core):");
    for (const auto &[name, seconds] : live->threads) std::printf(" %s %.1f%%", name.c_str(), share(seconds));
    std::printf("\n");
    std::printf("  output: %llu avatar frames, %llu JPEGs encoded, %llu JPEG parts sent to viewers, %llu "
                "video frames dropped\n",
                static_cast<unsigned long long>(live->output_), static_cast<unsigned long long>(live->encoded),
                static_cast<unsigned long long>(live->sent), static_cast<unsigned long long>(live->videoDropped));
    if (live->tiles > 0) {
        std::printf("  JPEG tiles encoded afresh: %.1f%% of %llu (the rest unchanged since the last JPEG)\n",
                    100.0 * static_cast<double>(live->tilesEncoded) / static_cast<double>(live->tiles),
                    static_cast<unsigned long long>(live->tiles));
    }
    std::printf("  latency (capture stamp -> output done): mean %.1f ms, p50 %.1f ms, p90 %.1f ms, p99 %.1f ms, "
                "max %.1f ms\n",
                mean(live->e2e) * 1e3, live->p50 * 1e3, live->p90 * 1e3, live->p99 * 1e3, live->e2e.max * 1e3);
    // The daemon's CPU: the whole process but the benchmark's own client threads (the viewers,
    // which stand for browsers elsewhere, and the main thread's probes and /proc sampling).
    const double daemonCpu = live->cpu - live->benchCpu;
    const double perFrame = 1e3 / static_cast<double>(std::max<std::uint64_t>(1, live->processed));
    std::printf("  CPU: %.2f s over %.2f s = %.0f%% of one core (%.2f ms per processed frame)\n",
                daemonCpu, live->wall, 100.0 * daemonCpu / live->wall, daemonCpu * perFrame);
    std::printf("  (the whole process: %.2f s = %.0f%% of one core, %.2f ms per frame, of which the "
                "benchmark's viewer client(s), probes and sampling %.2f s = %.1f%%)\n",
                live->cpu, 100.0 * live->cpu / live->wall, live->cpu * perFrame, live->benchCpu,
                100.0 * live->benchCpu / live->wall);
    if (!live->healthz.empty()) {
        std::vector<double> h = live->healthz;
        std::sort(h.begin(), h.end());
        std::printf("  /healthz read to EOF while live: %zu requests, median %.1f ms, max %.1f ms\n", h.size(),
                    h[h.size() / 2] * 1e3, h.back() * 1e3);
    }
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    std::printf("peak RSS: %.0f MB\n", static_cast<double>(u.ru_maxrss) / 1024.0);
    return 0;
}
