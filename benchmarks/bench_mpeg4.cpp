// Per-frame cost of the MPEG-4 maths: pose removal plus FAP extraction, and applying FAPs.
#include <benchmark/benchmark.h>

#include "core/mpeg4/faps.hpp"
#include "core/mpeg4/head_pose.hpp"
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
