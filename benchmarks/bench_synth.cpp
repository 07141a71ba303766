// Per-frame cost of expression synthesis on a stored target: FTD (the paper's one warp),
// geometry-only warping and Liu et al.'s ratio mapping, on a target face the size of the model
// crop and on a 640x480 portrait, in one run, with the FTD/Liu and FTD/geometry ratios at the end.
//
// Real data: the model trained by the CTest fixture model.train_franck (or FTD_BENCH_MODEL), the
// Mona Lisa as the target, and franck's first frames (dlib landmarks) as the performer.
// BM_SynthRegions compares it with the localised model of the fixture model.train_franck_local
// (or FTD_BENCH_LOCAL_MODEL), trained on the same frames with --regions local.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/ftd/model.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/synth/eyelids.hpp"
#include "core/synth/mouth.hpp"
#include "core/synth/ratio_transfer.hpp"
#include "core/synth/synthesizer.hpp"
#include "tools/common/performer_clip.hpp"

using namespace ftd;

namespace {

struct Fixture {
    std::shared_ptr<const texture::FtdModel> model;
    std::shared_ptr<const texture::FtdModel> localModel;  // null when its file is missing
    std::map<std::string, synth::TargetFace> targets;  // "crop", "640x480"
    synth::PerformerFrame neutral;
    std::vector<synth::PerformerFrame> frames;
    std::vector<mpeg4::FapVector> faps;
    std::shared_ptr<face::FaceLandmarker> landmarker;  // dlib's, for the response probes
};

[[noreturn]] void die(const std::string &msg) {
    std::cerr << "bench_synth: " << msg << "\n";
    std::exit(1);
}

std::string env(const char *name, const char *fallback) {
    const char *v = std::getenv(name);
    return v && *v ? v : fallback;
}

const Fixture &fixture() {
    static const Fixture f = [] {
        Fixture x;
        const std::string modelPath = env("FTD_BENCH_MODEL", FTD_TEST_MODEL);
        std::ifstream in(modelPath, std::ios::binary);
        if (!in) die(modelPath + ": no model (run `ctest --preset dev -R model.train_franck`, or set FTD_BENCH_MODEL)");
        auto m = texture::readModel(in, modelPath);
        if (!m) die(m.error().message);
        x.model = std::make_shared<texture::FtdModel>(std::move(*m));
        const std::string localPath = env("FTD_BENCH_LOCAL_MODEL", FTD_TEST_LOCAL_MODEL);
        if (std::ifstream li(localPath, std::ios::binary); li) {
            auto lm = texture::readModel(li, localPath);
            if (!lm) die(lm.error().message);
            x.localModel = std::make_shared<texture::FtdModel>(std::move(*lm));
        }

        auto lm = tools::openLandmarker(FTD_DLIB_LANDMARKS);
        if (!lm) die(lm.error().message);
        // The performer: franck's first 48 frames, FAPs against the clip's chosen neutral.
        tools::ClipOptions co;
        co.firstFrames = 48;
        co.maxFrames = 48;
        co.progress = false;
        auto clip = tools::loadPerformerClip(std::string(FTD_DATA_DIR) + "/franck.mp4", co, &*lm);
        if (!clip) die(clip.error().message);
        x.neutral = {clip->neutral.image, clip->neutral.fps};
        const auto fapus = *mpeg4::measureFapus(clip->neutral.fps);
        for (const auto &fr : clip->frames) {
            auto v = mpeg4::extractFapsFromFrame(fr.fps, clip->neutral.fps, fapus);
            if (!v) continue;
            x.frames.push_back({fr.image, fr.fps, fapus});  // with their units, as driven
            x.faps.push_back(*v);
        }

        // Targets: the Mona Lisa with her face at the model crop's scale in a crop-sized image,
        // and a 640x480 window of the painting around her face (82 px between the pupils).
        const cv::Mat jo = cv::imread(std::string(FTD_DATA_DIR) + "/joconde.jpg");
        if (jo.empty()) die("joconde.jpg missing (run scripts/fetch-data.sh)");
        auto full = synth::enrolTarget(jo, *lm);
        if (!full) die(full.error().message);
        const mpeg4::Similarity toCrop = texture::cropTransform(full->fps, x.model->layout);
        // The crop ends at the chin: the image extends it by a third below (and a little on the
        // other sides) so that the jaw has room, as a portrait would.
        const cv::Size cs = x.model->layout.size;
        const Point pad{cs.width / 6.0, cs.height / 10.0};
        mpeg4::Similarity place = toCrop;
        place.translation += pad;
        cv::Mat crop;
        const cv::Matx23d a(place.scale * std::cos(place.theta), -place.scale * std::sin(place.theta), place.translation.x,
                            place.scale * std::sin(place.theta), place.scale * std::cos(place.theta), place.translation.y);
        cv::warpAffine(jo, crop, a, cv::Size(cs.width + 2 * cs.width / 6, cs.height + cs.height / 10 + cs.height / 3),
                       cv::INTER_AREA, cv::BORDER_REPLICATE);
        synth::EnrolOptions eo;
        eo.minEyeDistance = 0;
        auto cropTarget = synth::enrolTarget(crop, place.apply(full->fps), eo);
        if (!cropTarget) die("crop target: " + cropTarget.error().message);
        x.targets.emplace("crop", std::move(*cropTarget));
        const cv::Point c(static_cast<int>(full->fps.at(9, 15).x), static_cast<int>(full->fps.at(9, 15).y));
        const cv::Rect win = cv::Rect(c.x - 320, c.y - 260, 640, 480) & cv::Rect(0, 0, jo.cols, jo.rows);
        if (win.size() != cv::Size(640, 480)) die("the 640x480 window does not fit the painting");
        mpeg4::FeaturePoints fps = full->fps;
        for (auto &p : fps.points()) p -= Point{static_cast<double>(win.x), static_cast<double>(win.y)};
        auto vga = synth::enrolTarget(jo(win), fps);
        if (!vga) die("640x480 target: " + vga.error().message);
        x.targets.emplace("640x480", std::move(*vga));
        x.landmarker = std::make_shared<face::FaceLandmarker>(std::move(*lm));
        return x;
    }();
    return f;
}

void bmSynth(benchmark::State &state, synth::Method method, const std::string &targetName, double oversample,
             bool response) {
    const Fixture &f = fixture();
    synth::SynthOptions o;
    o.method = method;
    o.oversample = oversample;
    if (response) {
        // The FAPs scaled by the target's response gains before the mesh moves.
        auto g = synth::measureResponse(f.model, f.targets.at(targetName), o, *f.landmarker);
        if (!g) {
            state.SkipWithError(g.error().message.c_str());
            return;
        }
        o.response = *g;
    }
    auto s = synth::Synthesizer::create(f.model, f.targets.at(targetName), o);
    if (!s) {
        state.SkipWithError(s.error().message.c_str());
        return;
    }
    if (method == synth::Method::Liu) {
        if (auto r = s->setPerformerNeutral(f.neutral); !r) {
            state.SkipWithError(r.error().message.c_str());
            return;
        }
    }
    cv::Mat frame;
    std::size_t i = 0;
    for (auto _ : state) {
        const std::size_t k = i++ % f.faps.size();
        auto r = s->render(f.faps[k], frame, &f.frames[k]);
        if (!r) {
            state.SkipWithError(r.error().message.c_str());
            return;
        }
        benchmark::DoNotOptimize(frame.data);
    }
    const cv::Rect reg = s->target().region;
    state.SetLabel(targetName + ", region " + std::to_string(reg.width) + "x" + std::to_string(reg.height) +
                   ", Btemp " + std::to_string(s->btemp().cols) + "x" + std::to_string(s->btemp().rows) +
                   (response ? (o.response.identity() ? ", gains all 1" : ", with gains") : ""));
}

// The response gains' measurement at enrolment (21 renders and dlib fits, response.hpp); FTD per
// frame with the gains it finds is BM_Response/ftd_640x480 (bmSynth with `response`).
void bmResponse(benchmark::State &state) {
    const Fixture &f = fixture();
    std::string gains;
    for (auto _ : state) {
        auto g = synth::measureResponse(f.model, f.targets.at("640x480"), {}, *f.landmarker);
        if (!g) {
            state.SkipWithError(g.error().message.c_str());
            return;
        }
        gains = g->describe();
    }
    state.SetLabel("640x480: " + gains);
}

// FTD per frame with the head still, rolled only (the face's whole warp rebuilt per frame, as
// before yaw and pitch), and turned in 3D (yaw and pitch too, and the fold check): the pose
// changes every frame, as a visitor's does.
void bmSynthHead(benchmark::State &state, int motion) {
    const Fixture &f = fixture();
    auto s = synth::Synthesizer::create(f.model, f.targets.at("640x480"));
    if (!s) {
        state.SkipWithError(s.error().message.c_str());
        return;
    }
    cv::Mat frame;
    std::size_t i = 0;
    for (auto _ : state) {
        const std::size_t k = i++ % f.faps.size();
        const double a = 0.5 + 0.5 * std::sin(0.1 * static_cast<double>(k));  // 0..1
        synth::HeadPose h;
        if (motion >= 1) h.roll = 0.15 * a;
        if (motion >= 2) h.yaw = 0.25 * a, h.pitch = -0.15 * a;  // up to the bounds, 15 and 10 degrees
        auto r = s->render(f.faps[k], frame, &f.frames[k], h);
        if (!r) {
            state.SkipWithError(r.error().message.c_str());
            return;
        }
        benchmark::DoNotOptimize(frame.data);
    }
    state.SetLabel("640x480, ftd, oversample 2");
}

// FTD per frame (640x480, the default oversampling, the head still) with the global model and the
// localised one; and the part of it that differs, the SVR banks and the conditioned ratio image.
void bmSynthRegions(benchmark::State &state, bool local, bool ratioOnly) {
    const Fixture &f = fixture();
    const auto &model = local ? f.localModel : f.model;
    if (!model) {
        state.SkipWithError("no localised model (run `ctest --preset dev -R model.train_franck_local`, or set FTD_BENCH_LOCAL_MODEL)");
        return;
    }
    synth::SynthOptions o;
    auto s = synth::Synthesizer::create(model, f.targets.at("640x480"), o);
    auto t = synth::RatioTransfer::create(*model, o.transfer);
    if (!s || !t) {
        state.SkipWithError(s ? t.error().message.c_str() : s.error().message.c_str());
        return;
    }
    cv::Mat frame, ratio;
    std::vector<float> c(static_cast<std::size_t>(model->pca.components()));
    std::size_t i = 0;
    for (auto _ : state) {
        const std::size_t k = i++ % f.faps.size();
        if (ratioOnly) {
            model->predictCoefficients(f.faps[k], c.data());
            t->ratio(c.data(), ratio, 2.0f);
            benchmark::DoNotOptimize(ratio.data);
            continue;
        }
        auto r = s->render(f.faps[k], frame, &f.frames[k]);
        if (!r) {
            state.SkipWithError(r.error().message.c_str());
            return;
        }
        benchmark::DoNotOptimize(frame.data);
    }
    state.counters["eigenERIs"] = model->pca.components();
    state.SetLabel(std::string(local ? "localised" : "global") + ", " + std::to_string(model->pca.components()) + " eigenERIs");
}

// The conditioned ratio of a frame with the texture's gate for the whole face or per region
// (TransferOptions::gatePerRegion): the gates' energies and the blend of four strengths per pixel.
void bmTextureGate(benchmark::State &state, bool perRegion) {
    const Fixture &f = fixture();
    synth::TransferOptions o;
    o.gatePerRegion = perRegion;
    auto t = synth::RatioTransfer::create(*f.model, o);
    const auto fapus = f.targets.at("640x480").fapus;
    if (!t) {
        state.SkipWithError(t.error().message.c_str());
        return;
    }
    cv::Mat ratio;
    std::vector<float> c(static_cast<std::size_t>(f.model->pca.components()));
    std::size_t i = 0;
    for (auto _ : state) {
        const std::size_t k = i++ % f.faps.size();
        f.model->predictCoefficients(f.faps[k], c.data());
        t->ratio(c.data(), ratio, synth::textureStrengths(o, f.faps[k], fapus));
        benchmark::DoNotOptimize(ratio.data);
    }
    state.SetLabel(perRegion ? "gate per region" : "one gate");
}

// The avatar at rest with nobody there: the same (zero) FAPs and head every frame, so the last
// warped face is reused (only the composite is redone), against a face that changes per frame.
void bmSynthRest(benchmark::State &state) {
    const Fixture &f = fixture();
    auto s = synth::Synthesizer::create(f.model, f.targets.at("640x480"));
    if (!s) {
        state.SkipWithError(s.error().message.c_str());
        return;
    }
    cv::Mat frame;
    for (auto _ : state) {
        auto r = s->render(mpeg4::FapVector{}, frame, nullptr, synth::HeadPose{});
        if (!r) {
            state.SkipWithError(r.error().message.c_str());
            return;
        }
        benchmark::DoNotOptimize(frame.data);
    }
    state.SetLabel("640x480, ftd, oversample 2, zero FAPs every frame");
}

// The control points alone (FAPs applied, the turn, and for yaw/pitch the fold check): what the
// 3D turn adds to the roll's in-plane one, away from the remap's noise.
void bmHeadControl(benchmark::State &state, int motion) {
    const Fixture &f = fixture();
    auto s = synth::Synthesizer::create(f.model, f.targets.at("640x480"));
    if (!s) {
        state.SkipWithError(s.error().message.c_str());
        return;
    }
    std::size_t i = 0;
    for (auto _ : state) {
        const std::size_t k = i++ % f.faps.size();
        const double a = 0.5 + 0.5 * std::sin(0.1 * static_cast<double>(k));
        synth::HeadPose h;
        if (motion >= 1) h.roll = 0.15 * a;
        if (motion >= 2) h.yaw = 0.25 * a, h.pitch = -0.15 * a;
        auto c = s->warp().movedControl(f.faps[k], h);
        benchmark::DoNotOptimize(c.data());
    }
}

// The mouth's cavity alone on the 640x480 Mona Lisa, opened by a jaw drop: drawn (a .fap file)
// and filled from the performer's own open mouth (live), away from the whole frame's noise.
void bmMouth(benchmark::State &state, bool live) {
    const Fixture &f = fixture();
    const synth::TargetFace &t = f.targets.at("640x480");
    const synth::MouthCavity mouth = synth::MouthCavity::create(t);
    mpeg4::FapVector open{};
    open[*mpeg4::productFapIndex(3)] = 500;
    open[*mpeg4::productFapIndex(5)] = -500;
    const mpeg4::FeaturePoints moved = mpeg4::applyFaps(t.fps, t.fapus, open);
    synth::PerformerFrame performer = f.frames.front();
    // Their mouth opened by a fifth of their eye distance, so the live path is taken.
    performer.fps.at(2, 3).y += 0.2 * std::hypot(performer.fps.at(3, 5).x - performer.fps.at(3, 6).x,
                                                 performer.fps.at(3, 5).y - performer.fps.at(3, 6).y);
    cv::Mat frame = t.image.clone();
    for (auto _ : state) {
        const double d = live ? mouth.draw(moved, frame, performer.image, performer.fps) : mouth.draw(moved, frame);
        benchmark::DoNotOptimize(d);
    }
}

// The lids of both eyes closing (`irisd` FAPU of FAPs 19 and 20; 1024 shuts them): the fill of
// the covered skin is the lids' cost.
void bmLids(benchmark::State &state, double irisd) {
    const Fixture &f = fixture();
    const synth::TargetFace &t = f.targets.at("640x480");
    const synth::EyeLids lids = synth::EyeLids::create(t);
    mpeg4::FapVector shut{};
    shut[*mpeg4::productFapIndex(19)] = irisd;
    shut[*mpeg4::productFapIndex(20)] = irisd;
    const mpeg4::FeaturePoints moved = mpeg4::applyFaps(t.fps, t.fapus, shut);
    cv::Mat frame = t.image.clone();
    for (auto _ : state) {
        t.image.copyTo(frame);
        benchmark::DoNotOptimize(lids.draw(moved, frame));
    }
}

// Per benchmark name, the CPU time per iteration in ms, the least over the repetitions: other
// load on a shared machine only ever adds time, for the closing ratios.
class RatioReporter : public benchmark::ConsoleReporter {
public:
    void ReportRuns(const std::vector<Run> &runs) override {
        for (const Run &r : runs) {
            if (r.run_type != Run::RT_Iteration || r.iterations <= 0 || r.error_occurred) continue;
            const double ms = 1e3 * r.cpu_accumulated_time / static_cast<double>(r.iterations);
            auto it = ms_.find(r.benchmark_name());
            if (it == ms_.end() || ms < it->second) ms_[r.benchmark_name()] = ms;
        }
        ConsoleReporter::ReportRuns(runs);
    }
    void Finalize() override {
        ConsoleReporter::Finalize();
        std::printf("\nper-frame CPU time (ms, one thread, best of the repetitions) and ratios\n%-22s %9s %9s %9s %10s %10s\n", "target", "ftd", "geometry", "liu", "ftd/liu",
                    "ftd/geom");
        for (const char *t : {"crop", "640x480"}) {
            for (const char *os : {"1", "2"}) {
                const std::string k = std::string(t) + "/oversample:" + os;
                const double a = get("ftd/" + k), g = get("geometry/" + k), l = get("liu/" + k);
                if (a > 0 && l > 0 && g > 0) {
                    std::printf("%-22s %9.3f %9.3f %9.3f %10.2f %10.2f\n", k.c_str(), a, g, l, a / l, a / g);
                }
            }
        }
        for (const char *part : {"frame", "ratio"}) {
            const double g = exact(std::string("BM_SynthRegions/") + part + "/global"), l = exact(std::string("BM_SynthRegions/") + part + "/local");
            if (g > 0 && l > 0) std::printf("\nregions, %s: global %.3f ms, local %.3f ms (local/global %.2fx)", part, g, l, l / g);
        }
        std::printf("\n");
        const double still = get("head:still"), roll = get("head:roll"), turned = get("head:turned");
        if (still > 0 && roll > 0 && turned > 0) {
            std::printf("\nhead motion, 640x480 ftd: still %.3f ms, roll %.3f ms (%.2fx), roll+yaw+pitch %.3f ms (%.2fx)\n",
                        still, roll, roll / still, turned, turned / still);
        }
    }

private:
    double get(const std::string &key) const {  // "ftd/crop/oversample:1"
        for (const auto &[name, ms] : ms_) {
            if (name.rfind("BM_SynthHead/" + key.substr(key.find(':') + 1) + "/", 0) == 0 && key.rfind("head:", 0) == 0) return ms;
            if (name.rfind("BM_Synth/" + key + "/", 0) == 0) return ms;
        }
        return 0;
    }
    double exact(const std::string &prefix) const {  // "BM_SynthRegions/frame/local"
        for (const auto &[name, ms] : ms_) {
            if (name.rfind(prefix + "/", 0) == 0 || name == prefix) return ms;
        }
        return 0;
    }
    std::map<std::string, double> ms_;
};

}  // namespace

int main(int argc, char **argv) {
    for (const char *t : {"crop", "640x480"}) {
        for (double os : {1.0, 2.0}) {
            for (auto [name, m] : {std::pair{"ftd", synth::Method::Ftd}, std::pair{"geometry", synth::Method::Geometry},
                                   std::pair{"liu", synth::Method::Liu}}) {
                const std::string n = std::string("BM_Synth/") + name + "/" + t + "/oversample:" + (os == 1.0 ? "1" : "2");
                benchmark::RegisterBenchmark(n.c_str(), bmSynth, m, std::string(t), os, false)
                    ->Unit(benchmark::kMillisecond)
                    ->Repetitions(5)
                    ->MinTime(0.2);
            }
        }
    }
    for (auto [name, motion] : {std::pair{"still", 0}, std::pair{"roll", 1}, std::pair{"turned", 2}}) {
        const std::string n = std::string("BM_SynthHead/") + name;
        benchmark::RegisterBenchmark(n.c_str(), bmSynthHead, motion)->Unit(benchmark::kMillisecond)->Repetitions(5)->MinTime(0.2);
        const std::string c = std::string("BM_HeadControl/") + name;
        benchmark::RegisterBenchmark(c.c_str(), bmHeadControl, motion)->Unit(benchmark::kMicrosecond)->Repetitions(5)->MinTime(0.1);
    }
    benchmark::RegisterBenchmark("BM_Mouth/drawn", bmMouth, false)->Unit(benchmark::kMicrosecond)->Repetitions(5)->MinTime(0.1);
    benchmark::RegisterBenchmark("BM_Mouth/live", bmMouth, true)->Unit(benchmark::kMicrosecond)->Repetitions(5)->MinTime(0.1);
    benchmark::RegisterBenchmark("BM_Lids/half_shut", bmLids, 600.0)->Unit(benchmark::kMicrosecond)->Repetitions(5)->MinTime(0.1);
    benchmark::RegisterBenchmark("BM_Lids/shut", bmLids, 1024.0)->Unit(benchmark::kMicrosecond)->Repetitions(5)->MinTime(0.1);
    for (const char *part : {"frame", "ratio"}) {
        for (bool local : {false, true}) {
            const std::string n = std::string("BM_SynthRegions/") + part + (local ? "/local" : "/global");
            benchmark::RegisterBenchmark(n.c_str(), bmSynthRegions, local, std::string(part) == "ratio")
                ->Unit(benchmark::kMillisecond)->Repetitions(5)->MinTime(0.2);
        }
    }
    benchmark::RegisterBenchmark("BM_TextureGate/face", bmTextureGate, false)->Unit(benchmark::kMicrosecond)->Repetitions(5)->MinTime(0.2);
    benchmark::RegisterBenchmark("BM_TextureGate/region", bmTextureGate, true)->Unit(benchmark::kMicrosecond)->Repetitions(5)->MinTime(0.2);
    benchmark::RegisterBenchmark("BM_Response/measure", bmResponse)->Unit(benchmark::kMillisecond)->Repetitions(3)->MinTime(0.5);
    benchmark::RegisterBenchmark("BM_Response/ftd_640x480", bmSynth, synth::Method::Ftd, std::string("640x480"), 2.0, true)->Unit(benchmark::kMillisecond)->Repetitions(5)->MinTime(0.2);
    benchmark::RegisterBenchmark("BM_SynthRest", bmSynthRest)->Unit(benchmark::kMillisecond)->Repetitions(5)->MinTime(0.2);
    // One core: OpenCV would otherwise spread remaps over the (shared) cores, and per-frame cost
    // on one core is what the device budget is about.
    cv::setNumThreads(1);
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    fixture();  // loads before timing starts
    RatioReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    benchmark::Shutdown();
    return 0;
}
