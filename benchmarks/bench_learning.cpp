// The learning unit's costs on real data (300 frames of franck.mp4): training time, model size,
// load time, and per-frame prediction (SVR bank + ratio-image reconstruction).
#include <benchmark/benchmark.h>

#include <cstdio>

#include "core/ftd/model.hpp"
#include "core/ftd/trainer.hpp"
#include "tools/common/performer_clip.hpp"

using namespace ftd;
using namespace ftd::texture;

namespace {

const AlignedSet &franck300() {
    static const AlignedSet set = [] {
        auto lm = tools::openLandmarker(FTD_DLIB_LANDMARKS);
        tools::ClipOptions o;
        o.maxFrames = 300;
        o.progress = false;
        auto clip = tools::loadPerformerClip(std::string(FTD_DATA_DIR) + "/franck.mp4", o, &*lm);
        if (!clip) {
            std::fprintf(stderr, "%s\n", clip.error().message.c_str());
            std::abort();
        }
        return std::move(*alignFrames(clip->neutral, clip->frames, TrainerOptions{}));
    }();
    return set;
}

TrainerOptions benchOptions() {
    TrainerOptions o;
    o.regressor.searchSeconds = 10;
    return o;
}

const FtdModel &model() {
    static const FtdModel m = std::move(*trainModel(franck300(), {}, benchOptions()));
    return m;
}

mpeg4::FapVector someFaps(int i) {
    mpeg4::FapVector v;
    for (int k = 0; k < 31; ++k) v[static_cast<std::size_t>(k)] = franck300().faps(i % 300, k);
    return v;
}

}  // namespace

static void BM_Train300Frames(benchmark::State &state) {
    franck300();
    for (auto _ : state) {
        TrainReport r;
        auto m = trainModel(franck300(), {}, benchOptions(), &r);
        benchmark::DoNotOptimize(m);
        state.counters["components"] = r.components;
        state.counters["model_MB"] = static_cast<double>(serialiseModel(*m).size()) / 1e6;
        state.counters["support_vectors"] = m->regressor.supportVectors();
    }
}
BENCHMARK(BM_Train300Frames)->Iterations(1)->Unit(benchmark::kSecond);

static void BM_LoadModel(benchmark::State &state) {
    const std::string bytes = serialiseModel(model());
    for (auto _ : state) benchmark::DoNotOptimize(parseModel(bytes, "bench.ftd"));
    state.counters["model_MB"] = static_cast<double>(bytes.size()) / 1e6;
}
BENCHMARK(BM_LoadModel)->Unit(benchmark::kMillisecond);

static void BM_PredictCoefficients(benchmark::State &state) {
    std::vector<float> c(static_cast<std::size_t>(model().pca.components()));
    int i = 0;
    for (auto _ : state) {
        model().predictCoefficients(someFaps(i++), c.data());
        benchmark::DoNotOptimize(c.data());
    }
    state.counters["components"] = model().pca.components();
}
BENCHMARK(BM_PredictCoefficients)->Unit(benchmark::kMicrosecond);

// The per-frame prediction the synthesis needs: SVR bank + eigenERI reconstruction to a
// crop-size ratio image.
static void BM_PredictRatioImage(benchmark::State &state) {
    int i = 0;
    for (auto _ : state) benchmark::DoNotOptimize(model().predictRatio(someFaps(i++)));
    state.counters["components"] = model().pca.components();
}
BENCHMARK(BM_PredictRatioImage)->Unit(benchmark::kMicrosecond);
