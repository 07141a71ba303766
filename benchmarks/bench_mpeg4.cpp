// Per-frame cost of the MPEG-4 maths: pose removal plus FAP extraction, and applying FAPs; the
// tracker's additions per frame: the 3D head pose with frontal FPs, and the face histogram.
#include <benchmark/benchmark.h>

#include <cmath>

#include <opencv2/core.hpp>

#include "core/mpeg4/faps.hpp"
#include "core/mpeg4/head_pose.hpp"
#include "core/mpeg4/head_pose_3d.hpp"
#include "core/track/face_appearance.hpp"
#include "tests/support/synthetic_face.hpp"

using namespace ftd::mpeg4;

static void BM_ExtractFapsWithPose(benchmark::State &state) {
    const auto n = ftd::test::syntheticNeutralFace();
    const auto u = *measureFapus(n);
    Similarity s{1.2, 0.1, {3, 4}};
    const auto frame = s.apply(n);
    for (auto _ : state) benchmark::DoNotOptimize(extractFapsFromFrame(frame, n, u));
}
BENCHMARK(BM_ExtractFapsWithPose);

static void BM_ApplyFaps(benchmark::State &state) {
    const auto n = ftd::test::syntheticNeutralFace();
    const auto u = *measureFapus(n);
    FapVector f{};
    f.fill(100);
    for (auto _ : state) benchmark::DoNotOptimize(applyFaps(n, u, f));
}
BENCHMARK(BM_ApplyFaps);

namespace {
// The mean face turned 15 degrees and scaled to a face about 150 px wide in a 640x480 frame.
IbugLandmarks turnedFace() {
    IbugLandmarks lm{};
    const double c = std::cos(0.26), s = std::sin(0.26);
    for (std::size_t i = 0; i < kIbugCount; ++i) {
        const Point3 &p = kMeanFace3d[i];
        lm[i] = {320 + 1.5 * (c * p.x + s * p.z), 240 + 1.5 * p.y};
    }
    return lm;
}
}  // namespace

static void BM_HeadPose3dAndFrontalFps(benchmark::State &state) {
    const IbugLandmarks lm = turnedFace();
    const FeaturePoints fps = fromIbug68(lm);
    const double focal = state.range(0) ? focalLengthPx(640, kDefaultHorizontalFovDegrees) : 0.0;
    for (auto _ : state) {
        auto pose = fitHeadPose3d(lm);
        // As the tracker does it: with the landmarks' turn slide and a 640-wide camera's
        // perspective (range(0) 1; 0 without it).
        benchmark::DoNotOptimize(frontalFeaturePoints(fps, *pose, kMeanFace3d, &kTurnSlide, focal));
    }
}
BENCHMARK(BM_HeadPose3dAndFrontalFps)->Arg(0)->Arg(1);

static void BM_FaceHistogram(benchmark::State &state) {
    cv::Mat frame(480, 640, CV_8UC3);
    cv::randu(frame, 0, 255);
    const IbugLandmarks lm = turnedFace();
    for (auto _ : state) benchmark::DoNotOptimize(ftd::track::faceHistogram(frame, lm));
}
BENCHMARK(BM_FaceHistogram);
