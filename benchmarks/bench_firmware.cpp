// ftd_bench_firmware: the whole daemon pipeline (replay -> tracker -> FTD synthesis of the Mona
// Lisa -> JPEG for the page, video sink off) on a 640x480 replay of cap13 (upscaled), live at
// 30 fps (realtime=1): per-frame cost of each stage, latency from the frame's capture stamp to the end
// of the output stage, frames dropped, the share of one core the process used, the peak RSS, and
// the time a /healthz request takes read to the end of its connection while the pipeline runs.
// (An as-fast-as-possible replay says little here: decoding outruns the pipeline, the queues
// drop nearly every frame and the tracker mostly searches.)
// A program printing figures (each a whole-run measurement), like ftd_bench_track.
// Usage: ftd_bench_firmware --model M.ftd [--target IMAGE] [--frames N]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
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

struct Run {
    double wall = 0, cpu = 0;
    Metrics::StageStats track, render, output, e2e;
    std::uint64_t captured = 0, processed = 0, dropped = 0;
    std::vector<double> healthz;  // seconds per /healthz request, read to EOF
};

Result<Run> runOnce(const Config &c) {
    auto d = Daemon::create(c, makeRenderer);
    if (!d) return d.error();
    const double cpu0 = cpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    (*d)->start();
    Run r;
    while (!(*d)->finished()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        // What an operator's probe sees while the pipeline runs: /healthz read to the end of the
        // connection (the server used to end it only at its accept loop's next 1 s wake-up).
        const auto h0 = std::chrono::steady_clock::now();
        const std::string reply = ftd::testing::httpGet((*d)->httpPort(), "/healthz");
        if (reply.rfind("HTTP/1.1 200", 0) == 0) {
            r.healthz.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - h0).count());
        }
    }
    r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.cpu = cpuSeconds() - cpu0;
    Metrics &m = (*d)->metrics();
    r.track = m.stage(Stage::Track);
    r.render = m.stage(Stage::Render);
    r.output = m.stage(Stage::Output);
    r.e2e = m.stage(Stage::EndToEnd);
    r.captured = m.framesCaptured;
    r.processed = m.framesProcessed;
    r.dropped = m.framesQueueDropped + m.framesSourceDropped;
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
    int code = 0;
    if (!args.parse(argc, argv, code)) return code;
    if (!args.has("model")) {
        std::cerr << "ftd_bench_firmware: --model is required\n";
        return 2;
    }
    const long frames = args.getInt("frames", 30, 765);
    const std::string clip = "/tmp/ftd_bench_firmware_640x480.avi";
    {
        cv::VideoCapture in(FTD_DATA_DIR "/cap13_edit2.mp4");
        cv::VideoWriter out(clip, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0,
                            cv::Size(640, 480));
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
    std::printf("clip: cap13, %ld frames upscaled to 640x480, 30 fps; avatar: %s (max width %d)\n",
                frames, c.avatar.target.c_str(), c.avatar.maxWidth);

    c.source.uri = "replay:" + clip + "?realtime=1";
    auto live = runOnce(c);
    if (!live) {
        std::cerr << live.error().message << "\n";
        return 1;
    }
    std::printf("live at 30 fps: %llu captured, %llu processed, %llu dropped in %.2f s\n",
                static_cast<unsigned long long>(live->captured),
                static_cast<unsigned long long>(live->processed),
                static_cast<unsigned long long>(live->dropped), live->wall);
    std::printf("  per frame: track %.2f ms, render (FTD) %.2f ms, output (JPEG) %.2f ms; "
                "total %.2f ms (max track %.1f, render %.1f)\n",
                mean(live->track) * 1e3, mean(live->render) * 1e3, mean(live->output) * 1e3,
                (mean(live->track) + mean(live->render) + mean(live->output)) * 1e3,
                live->track.max * 1e3, live->render.max * 1e3);
    std::printf("  latency (capture stamp -> output done): mean %.1f ms, max %.1f ms\n",
                mean(live->e2e) * 1e3, live->e2e.max * 1e3);
    std::printf("  CPU: %.2f s over %.2f s = %.0f%% of one core\n", live->cpu, live->wall,
                100.0 * live->cpu / live->wall);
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
