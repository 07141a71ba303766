// Camera-driver costs: the replay source as fast as possible on franck.mp4, and the raw-frame
// conversions to BGR (and grey) at 640x480 that every live frame pays.
#include <benchmark/benchmark.h>

#include <linux/videodev2.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "drivers/camera/convert.hpp"
#include "drivers/replay/replay_source.hpp"
#include "drivers/v4l2/simulated_v4l2.hpp"

using namespace ftd::drivers;
using namespace std::chrono_literals;

namespace {

// A natural picture (the Mona Lisa when the data is there), so that JPEG costs what it would.
cv::Mat picture640() {
    cv::Mat img;
#ifdef FTD_DATA_DIR
    img = cv::imread(std::string(FTD_DATA_DIR) + "/joconde.jpg");
#endif
    if (img.empty()) return simulatedScene({640, 480}, 0);
    cv::Mat out;
    cv::resize(img, out, {640, 480}, 0, 0, cv::INTER_AREA);
    return out;
}

struct Raw {
    std::vector<std::uint8_t> bytes;
    ImageView view;
};

Raw raw640(std::uint32_t fourcc) {
    Raw r;
    const std::size_t stride = fourcc == V4L2_PIX_FMT_YUYV   ? 1280
                               : fourcc == V4L2_PIX_FMT_NV12 ? 640
                                                             : 0;
    r.bytes = encodeForV4l2(picture640(), fourcc, stride);
    r.view = {*fromV4l2Fourcc(fourcc), 640, 480, stride, r.bytes.data(), r.bytes.size(), nullptr};
    return r;
}

void convertBench(benchmark::State &state, std::uint32_t fourcc, bool grey) {
    const Raw r = raw640(fourcc);
    cv::Mat out;
    for (auto _ : state) {
        auto ok = grey ? convertToGrey(r.view, out) : convertToBgr(r.view, out);
        if (!ok) state.SkipWithError(ok.error().message.c_str());
        benchmark::DoNotOptimize(out.data);
    }
    state.SetItemsProcessed(state.iterations());
    state.counters["bytes_in"] = static_cast<double>(r.bytes.size());
}

void BM_YuyvToBgr640(benchmark::State &s) {
    convertBench(s, V4L2_PIX_FMT_YUYV, false);
}
void BM_Nv12ToBgr640(benchmark::State &s) {
    convertBench(s, V4L2_PIX_FMT_NV12, false);
}
void BM_MjpegToBgr640(benchmark::State &s) {
    convertBench(s, V4L2_PIX_FMT_MJPEG, false);
}
void BM_YuyvToGrey640(benchmark::State &s) {
    convertBench(s, V4L2_PIX_FMT_YUYV, true);
}
void BM_Nv12ToGrey640(benchmark::State &s) {
    convertBench(s, V4L2_PIX_FMT_NV12, true);
}
void BM_MjpegToGrey640(benchmark::State &s) {
    convertBench(s, V4L2_PIX_FMT_MJPEG, true);
}
BENCHMARK(BM_YuyvToBgr640)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_Nv12ToBgr640)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_MjpegToBgr640)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_YuyvToGrey640)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_Nv12ToGrey640)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_MjpegToGrey640)->Unit(benchmark::kMicrosecond)->UseRealTime();

#ifdef FTD_DATA_DIR
// One iteration is one nextFrame() of franck.mp4 (360x288 MPEG-4), looping, no pacing.
void BM_ReplayFranckAsFastAsPossible(benchmark::State &state) {
    ReplaySource src({std::string(FTD_DATA_DIR) + "/franck.mp4", true, false, 0, -1, 0},
                     makeSteadyClock());
    if (!src.start()) {
        state.SkipWithError("cannot open franck.mp4 (run scripts/fetch-data.sh)");
        return;
    }
    for (auto _ : state) {
        auto f = src.nextFrame(1s);
        if (!f) {
            state.SkipWithError(f.error().message.c_str());
            break;
        }
        benchmark::DoNotOptimize(f->bgr()->data);
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ReplayFranckAsFastAsPossible)->Unit(benchmark::kMicrosecond)->UseRealTime();
#endif

}  // namespace
