// The shape predictor's fit, the tracker's largest cost (benchmarks/README.md): 68 landmarks on
// a franck frame at the tracker's 400 px fit box. "warm": the same fit again and again, so the
// leaves it reads stay in the caches (ftd_bench_track's situation: consecutive frames read
// mostly the same leaves); "cold": 64 MB are written between fits (not timed), so every leaf
// comes from memory, as in the daemon, where the renderer's frames pass through the caches
// between two fits.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/face/face_landmarker.hpp"

namespace {

struct Fixture {
    std::optional<ftd::face::FaceLandmarker> landmarker;
    cv::Mat grey;
    cv::Rect2d box;
};

const Fixture &fixture() {
    static const Fixture f = [] {
        Fixture x;
        std::ifstream in(FTD_DLIB_LANDMARKS, std::ios::binary);
        auto lm = ftd::face::FaceLandmarker::create(in, FTD_DLIB_LANDMARKS);
        if (!lm) {
            std::fprintf(stderr, "bench_face: %s\n", lm.error().message.c_str());
            std::exit(1);
        }
        x.landmarker.emplace(std::move(*lm));
        cv::VideoCapture cap(FTD_DATA_DIR "/franck.mp4");
        cv::Mat frame;
        for (int i = 0; i < 30 && cap.read(frame); ++i) {
        }
        if (frame.empty()) {
            std::fprintf(stderr, "bench_face: cannot read %s\n", FTD_DATA_DIR "/franck.mp4");
            std::exit(1);
        }
        cv::cvtColor(frame, x.grey, cv::COLOR_BGR2GRAY);
        const auto faces = x.landmarker->detect(x.grey, {});
        if (faces.empty()) {
            std::fprintf(stderr, "bench_face: no face in franck's frame 30\n");
            std::exit(1);
        }
        x.box = faces.front().rect;
        return x;
    }();
    return f;
}

void BM_Fit(benchmark::State &state) {
    const Fixture &f = fixture();
    const bool cold = state.range(0) != 0;
    std::vector<unsigned char> evict(cold ? std::size_t{64} << 20 : 0);
    const ftd::face::FitOptions options{400.0};
    unsigned char v = 0;
    for (auto _ : state) {
        if (cold) {
            state.PauseTiming();
            for (std::size_t i = 0; i < evict.size(); i += 64) evict[i] = ++v;
            benchmark::ClobberMemory();
            state.ResumeTiming();
        }
        benchmark::DoNotOptimize(f.landmarker->fit(f.grey, f.box, options));
    }
}
BENCHMARK(BM_Fit)->ArgName("cold")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
