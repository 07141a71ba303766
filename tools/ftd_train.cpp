// ftd-train: learns an FTD model (eigenERIs + SVR bank) from recorded performer clips.
#include <chrono>
#include <ctime>
#include <iostream>

#include <nlohmann/json.hpp>

#include "core/ftd/model.hpp"
#include "core/ftd/trainer.hpp"
#include "drivers/files/file_io.hpp"
#include "common/cli/cli.hpp"
#include "tools/common/performer_clip.hpp"
#include "tools/common/train_options.hpp"

using namespace ftd;
using nlohmann::json;

namespace {
constexpr int kExitFailed = 1;  // the data could not make a model (nothing was written)
constexpr int kExitUsage = 2;

std::string isoNow() {
    const std::time_t t = std::time(nullptr);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
    return buf;
}
}  // namespace

static int run(int argc, char **argv) {
    cli::Parser args("ftd-train", "--clip PATH [--clip PATH ...] --out MODEL.ftd [options]",
                     "Learns a facial texture driving model from performer clips: FPs per frame, "
                     "FAPs, expression\nratio images, eigenERI PCA and one SVR per component. "
                     "The model is written atomically:\na failed training never replaces a good "
                     "model.\n\nexit status: 0 model written, 1 training failed (message says "
                     "why), 2 bad command line.");
    args.option("clip", "PATH", "a performer clip (the first one's neutral defines the model geometry)",
                std::nullopt, true);
    args.option("out", "MODEL", "the model file to write");
    tools::declareLearningOptions(args);
    args.flag("json", "print the summary as JSON on stdout");
    int code = 0;
    if (!args.parse(argc, argv, code)) return code;
    const auto clips = args.all("clip");
    if (clips.empty() || !args.has("out")) {
        std::cerr << "ftd-train: --clip and --out are required (see ftd-train --help)\n";
        return kExitUsage;
    }
    tools::ClipOptions clipOpts;
    texture::TrainerOptions trainOpts;
    try {
        clipOpts = tools::clipOptions(args);
        trainOpts = tools::trainerOptions(args);
    } catch (const std::exception &e) {
        std::cerr << "ftd-train: " << e.what() << "\n";
        return kExitUsage;
    }
    const std::string out = args.get("out");
    const auto start = std::chrono::steady_clock::now();

    std::optional<face::FaceLandmarker> landmarker;
    if (clipOpts.annotations.empty()) {
        auto lm = tools::openLandmarker(args.get("landmarks"));
        if (!lm) {
            std::cerr << "ftd-train: " << lm.error().message << "\n";
            return kExitFailed;
        }
        landmarker.emplace(std::move(*lm));
    }
    json meta;
    meta["tool"] = "ftd-train";
    meta["date"] = isoNow();
    meta["clips"] = json::array();
    std::optional<texture::AlignedSet> set;
    for (const std::string &path : clips) {
        auto clip = tools::loadPerformerClip(path, clipOpts, landmarker ? &*landmarker : nullptr);
        if (!clip) {
            std::cerr << "ftd-train: " << clip.error().message << "\n";
            return kExitFailed;
        }
        for (const auto &w : clip->warnings) std::cerr << "ftd-train: warning: " << path << ": " << w << "\n";
        if (!set) {
            auto s = texture::alignFrames(clip->neutral, clip->frames, trainOpts);
            if (!s) {
                std::cerr << "ftd-train: " << path << ": " << s.error().message << "\n";
                return kExitFailed;
            }
            set = std::move(*s);
        } else if (auto r = texture::appendFrames(*set, clip->neutral, clip->frames); !r) {
            std::cerr << "ftd-train: " << path << ": " << r.error().message << "\n";
            return kExitFailed;
        }
        meta["clips"].push_back({{"path", path}, {"fps", clip->fps}, {"decoded", clip->decoded},
                                 {"no_face", clip->noFace}, {"key_frames", clip->frames.size()},
                                 {"neutral_frame", clip->neutral.index}});
    }
    std::cerr << "ftd-train: " << set->crops.size() << " frames aligned ("
              << set->framesWithFlips << " with a folded warp triangle); learning...\n";
    texture::TrainReport report;
    auto model = texture::trainModel(*set, {}, trainOpts, &report);
    if (!model) {
        std::cerr << "ftd-train: training failed: " << model.error().message << "\n";
        return kExitFailed;
    }
    meta["frames"] = report.frames;
    meta["components"] = report.components;
    // Of the one eigenERI space, or of each region's (a localised model's spaces side by side
    // have no joint variance curve).
    auto curveOf = [](const texture::Pca &p) {
        json c = json::object();
        for (double v : {0.8, 0.9, 0.95, 0.97, 0.99}) c[std::to_string(v).substr(0, 4)] = p.componentsFor(v);
        return c;
    };
    if (!model->localised()) meta["components_for_variance"] = curveOf(model->pca);
    meta["variance"] = report.variance;
    meta["regressor"] = texture::toString(trainOpts.regressor.kind);
    meta["cv"] = {{"mse", report.search.cvMse}, {"scc", report.search.cvScc},
                  {"c", report.search.c}, {"gamma", report.search.gamma},
                  {"nu_or_epsilon", report.search.nuOrEpsilon}, {"lambda", report.search.lambda},
                  {"grid_points", report.search.tried}, {"truncated", report.search.truncated}};
    meta["crop"] = {trainOpts.layout.size.width, trainOpts.layout.size.height};
    meta["ratio"] = trainOpts.eri.colour ? "colour" : "luma";
    meta["eri_scale"] = trainOpts.eri.scale;
    int supportVectors = model->regressor.supportVectors();
    meta["regions"] = texture::toString(trainOpts.regions);
    if (model->localised()) {
        supportVectors = 0;
        meta["region_models"] = json::array();
        for (std::size_t i = 0; i < model->regions.size(); ++i) {
            const texture::RegionModel &r = model->regions[i];
            const texture::RegressorSearch &s = report.regionSearch[i];
            std::vector<int> faps;
            for (int f : r.faps) faps.push_back(mpeg4::kProductFaps[static_cast<std::size_t>(f)]);
            meta["region_models"].push_back({{"name", r.name}, {"faps", faps}, {"components", r.pca.components()},
                                             {"variance", r.pca.keptShare()},
                                             {"components_for_variance", curveOf(r.pca)}, {"support_vectors", r.regressor.supportVectors()},
                                             {"cv", {{"mse", s.cvMse}, {"scc", s.cvScc}, {"c", s.c}, {"gamma", s.gamma}}}});
            supportVectors += r.regressor.supportVectors();
        }
    }
    meta["support_vectors"] = supportVectors;
    model->metadataJson = meta.dump();
    const std::string bytes = texture::serialiseModel(*model);
    if (auto w = drivers::writeFileAtomic(out, bytes); !w) {
        std::cerr << "ftd-train: " << w.error().describe() << "\n";
        return kExitFailed;
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    meta["model"] = out;
    meta["model_bytes"] = bytes.size();
    meta["seconds"] = seconds;
    std::string curve;
    for (double v : {0.8, 0.9, 0.95, 0.97, 0.99}) {
        curve += (curve.empty() ? "" : ", ") + std::to_string(static_cast<int>(v * 100)) + "% in " +
                 std::to_string(model->pca.componentsFor(v));
    }
    if (model->localised()) curve = "per region (above)";
    if (args.isSet("json")) {
        std::cout << meta.dump(2) << "\n";
    } else {
        if (model->localised()) {
            for (const auto &r : meta["region_models"]) {
                std::printf("region      %-8s %3d eigenERIs (%.1f%% of its variance; 90%% in %d), %zu FAPs, CV SCC %.3f\n",
                            r["name"].get<std::string>().c_str(), r["components"].get<int>(),
                            100 * r["variance"].get<double>(), r["components_for_variance"]["0.90"].get<int>(),
                            r["faps"].size(), r["cv"]["scc"].get<double>());
            }
        }
        std::printf("model       %s (%.1f MB)\nframes      %d from %zu clip(s)\ncomponents  %d "
                    "(%.1f%% of the ratio-image variance)\nvariance    %s\nregressor   %s, %d support vectors, "
                    "CV (blocks) MSE %.3f SCC %.3f on the first %d components\ntime        %.1f s\n",
                    out.c_str(), bytes.size() / 1e6, report.frames, clips.size(), report.components,
                    100 * report.variance, curve.c_str(), texture::toString(trainOpts.regressor.kind),
                    supportVectors, report.search.cvMse, report.search.cvScc,
                    std::min(3, report.components), seconds);
    }
    return 0;
}

int main(int argc, char **argv) {
    // Whatever a library throws on an input nobody tried ends as a message and status 1.
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        std::cerr << "ftd-train: unexpected failure: " << e.what() << "\n";
        return 1;
    }
}
