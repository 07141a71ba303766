// ftd-synth: drives a stored target face (any neutral portrait) with FAPs through an FTD model:
// the paper's real-time synthesis, and the geometry-only and Liu et al. baselines.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <numeric>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/cli/cli.hpp"
#include "common/plot/plot.hpp"
#include "core/ftd/model.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/mpeg4/fapu.hpp"
#include "core/synth/synthesizer.hpp"
#include "drivers/files/file_io.hpp"
#include "drivers/files/image_file.hpp"
#include "tools/common/follow_report.hpp"
#include "tools/common/performer_clip.hpp"
#include "tools/common/texture_report.hpp"
#include "tools/synth/command_line.hpp"
#include "tools/synth/driving_faps.hpp"
#include "tools/synth/frame_sink.hpp"

using namespace ftd;
using nlohmann::json;

namespace {

constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

int fail(const std::string &msg, int code = kExitFailed) {
    std::cerr << "ftd-synth: " << msg << "\n";
    return code;
}

// How far a FAP vector carries the face, in eye distances squared: ranks expressions.
double expressiveness(const mpeg4::FapVector &f, const mpeg4::Fapus &u) {
    return synth::expressionEnergy(f, u);
}

// The neutral (least expressive, or given) and the most expressive frames, spread in time.
std::vector<int> sheetRows(const std::vector<double> &score, int neutral, int rows) {
    std::vector<int> out{neutral};
    const int n = static_cast<int>(score.size());
    const int gap = std::max(1, n / std::max(1, 2 * rows));
    std::vector<int> order(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
        return score[static_cast<std::size_t>(a)] > score[static_cast<std::size_t>(b)];
    });
    for (int i : order) {
        if (static_cast<int>(out.size()) >= rows) break;
        bool far = true;
        for (int j : out) far = far && std::abs(i - j) >= gap;
        if (far) out.push_back(i);
    }
    std::sort(out.begin() + 1, out.end());
    return out;
}

cv::Rect grown(const cv::Rect &r, double f, cv::Size bounds) {
    const int dx = static_cast<int>(r.width * f), dy = static_cast<int>(r.height * f);
    return cv::Rect(r.x - dx, r.y - dy, r.width + 2 * dx, r.height + 2 * dy) &
           cv::Rect(cv::Point(0, 0), bounds);
}

cv::Rect fpBox(const mpeg4::FeaturePoints &f) {
    std::vector<cv::Point2f> p;
    for (const Point &q : f.points())
        p.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
    return cv::boundingRect(p);
}

// The image padded (white) to the given height/width ratio, so the sheet does not stretch it.
cv::Mat letterbox(const cv::Mat &img, double aspect) {
    const int w = std::max(img.cols, static_cast<int>(std::lround(img.rows / aspect)));
    const int h = std::max(img.rows, static_cast<int>(std::lround(img.cols * aspect)));
    cv::Mat out;
    cv::copyMakeBorder(img, out, (h - img.rows) / 2, h - img.rows - (h - img.rows) / 2,
                       (w - img.cols) / 2, w - img.cols - (w - img.cols) / 2, cv::BORDER_CONSTANT,
                       cv::Scalar::all(255));
    return out;
}

Result<std::shared_ptr<const texture::FtdModel>> loadModel(const std::string &path, long maxMb) {
    if (auto ready = drivers::waitForInput(path); !ready) return ready.error();
    std::ifstream in(path, std::ios::binary);
    if (!in) return makeError(ErrorCode::NotFound, path + ": cannot open");
    auto m = texture::readModel(in, path, static_cast<std::uint64_t>(maxMb) << 20);
    if (!m && m.error().code == ErrorCode::InvalidArgument) {
        return makeError(m.error().code, m.error().message + " (--max-model-mb raises it)");
    }
    if (!m) return m.error();
    return std::shared_ptr<const texture::FtdModel>(
        std::make_shared<texture::FtdModel>(std::move(*m)));
}

// Per group, the gain the mesh moves by and the share dlib read without it.
json responseJson(const synth::ResponseGains &r) {
    json j = json::object();
    for (std::size_t g = 0; g < synth::kResponseGroupCount; ++g) {
        j[synth::responseGroupName(static_cast<synth::ResponseGroup>(g))] = {
            {"gain", r.gain[g]}, {"read", r.read[g]}, {"read_error", r.error[g]}};
    }
    return j;
}

}  // namespace

static int run(int argc, char **argv) {
    cli::Parser args = tools::synthParser();
    int code = 0;
    if (!args.parse(argc, argv, code)) return code;
    auto settings = tools::synthSettings(args);
    if (!settings) return fail(settings.error().message, kExitUsage);
    synth::SynthOptions opts = settings->opts;
    const synth::EnrolOptions enrol = settings->enrol;
    const int sheetRowCount = settings->sheetRows;
    double outFps = settings->outFps;
    const drivers::ImageLimits targetLimits = settings->targetLimits;
    const long maxModelMb = settings->maxModelMb;
    const bool compare = args.isSet("compare");
    const auto start = std::chrono::steady_clock::now();

    // ---- model and target
    const std::string targetPath = args.get("target");
    auto read = drivers::readImageFile(targetPath, targetLimits);
    if (!read) return fail("--target: " + read.error().message);
    const cv::Mat portrait = std::move(*read);
    auto model = loadModel(args.get("model"), maxModelMb);
    if (!model) return fail("--model: " + model.error().message);
    std::optional<face::FaceLandmarker> landmarker;
    std::vector<std::string> warnings;
    const bool needDlib = !args.has("target-points") || args.has("drive");
    const bool response = args.get("response") == "auto";
    if (needDlib || response) {
        auto lm = tools::openLandmarker(args.get("landmarks"));
        if (lm)
            landmarker.emplace(std::move(*lm));
        else if (needDlib)
            return fail(lm.error().message);
        else
            warnings.push_back("--response auto: " + lm.error().message +
                               "; driven without response gains");
    }
    Result<synth::TargetFace> target = makeError(ErrorCode::Internal, "unset");
    if (args.has("target-points")) {
        auto pts = tools::readAnnotations(args.get("target-points"));
        if (!pts) return fail(pts.error().message);
        if (pts->empty()) return fail(args.get("target-points") + ": no FPs in the file");
        target = synth::enrolTarget(portrait, pts->front().second, enrol);
    } else {
        target = synth::enrolTarget(portrait, *landmarker, enrol);
    }
    if (!target) return fail(targetPath + ": " + target.error().message);
    const mpeg4::Fapus targetFapus = target->fapus;
    if (response && landmarker) {
        // A portrait whose response cannot be measured is still driven, by the FAPs as given.
        const auto t0 = std::chrono::steady_clock::now();
        auto gains = synth::measureResponse(*model, *target, opts, *landmarker);
        if (!gains) {
            warnings.push_back(targetPath + ": " + gains.error().message +
                               "; driven without response gains");
        } else {
            opts.response = *gains;
            if (!args.isSet("json")) {
                std::printf(
                    "response    %s (%.2f s)\n", gains->describe().c_str(),
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            }
        }
    }

    // ---- the FAPs (and, with --drive, the performer's frames)
    if (!target->otherFaces.empty() && !args.has("face"))
        warnings.push_back(targetPath + ": " + target->otherFaces);
    if (target->enlarged > 1) warnings.push_back(targetPath + ": " + synth::describeEnlarged(*target));
    if (!target->runsOff.empty()) warnings.push_back(targetPath + ": " + target->runsOff);
    auto driving = args.has("faps")
                       ? tools::fapsFromFile(args.get("faps"), settings->firstFrames, targetFapus)
                       : tools::fapsFromVideo(args.get("drive"), *settings, *landmarker);
    if (!driving) return fail(driving.error().message);
    for (const auto &w : driving->warnings) warnings.push_back(w);
    const std::vector<mpeg4::FapVector> &faps = driving->faps;
    const std::vector<synth::HeadPose> &heads = driving->heads;
    const std::vector<int> &frameOf = driving->frameOf;
    const std::vector<synth::PerformerFrame> &performer = driving->performer;
    const std::optional<synth::PerformerFrame> &performerNeutral = driving->performerNeutral;
    const mpeg4::Fapus performerFapus = driving->performerFapus;
    const double inFps = driving->fps;
    const int neutralRow = driving->neutralRow, poseFallbacks = driving->poseFallbacks;
    if (outFps <= 0) outFps = inFps;

    // ---- synthesizers: the target, and for the sheet the performer's own texture
    const synth::TargetFace targetFace = *target;
    auto synth = synth::Synthesizer::create(*model, *target, opts);
    if (!synth) return fail(synth.error().message);
    if (performerNeutral && opts.method == synth::Method::Liu) {
        if (auto r = synth->setPerformerNeutral(*performerNeutral); !r)
            return fail(r.error().message);
    }
    const bool wantSheet = args.has("sheet");
    std::optional<synth::Synthesizer> self, geometry, liu;
    cv::Rect selfView;
    if (wantSheet) {
        const texture::FtdModel &m = **model;
        synth::EnrolOptions selfEnrol;
        selfEnrol.minEyeDistance = 0;
        // The crop ends just below the chin: padded so that a dropping jaw has room.
        const int padX = m.neutralCrop.cols / 6, padTop = m.neutralCrop.rows / 10,
                  padBottom = m.neutralCrop.rows / 3;
        cv::Mat padded;
        cv::copyMakeBorder(m.neutralCrop, padded, padTop, padBottom, padX, padX,
                           cv::BORDER_REPLICATE);
        mpeg4::FeaturePoints selfFps = m.neutralFps();
        for (auto &p : selfFps.points())
            p += Point{static_cast<double>(padX), static_cast<double>(padTop)};
        auto selfTarget = synth::enrolTarget(padded, selfFps, selfEnrol);
        // On the sheet: the crop itself and a little below the chin, not the padding.
        selfView =
            cv::Rect(padX, padTop, m.neutralCrop.cols, m.neutralCrop.rows + m.neutralCrop.rows / 8);
        if (!selfTarget) return fail("the model's own neutral face: " + selfTarget.error().message);
        synth::SynthOptions so = opts;
        so.method = synth::Method::Ftd;
        so.transfer = synth::TransferOptions::raw(m);
        so.response = {};  // measured for the target, not for the model's own face
        auto s = synth::Synthesizer::create(*model, *selfTarget, so);
        if (!s) return fail(s.error().message);
        self.emplace(std::move(*s));
        if (compare) {
            synth::SynthOptions go = opts;
            go.method = synth::Method::Geometry;
            auto g = synth::Synthesizer::create(*model, targetFace, go);
            if (!g) return fail(g.error().message);
            geometry.emplace(std::move(*g));
            if (performerNeutral) {
                synth::SynthOptions lo = opts;
                lo.method = synth::Method::Liu;
                auto l = synth::Synthesizer::create(*model, targetFace, lo);
                if (!l) return fail(l.error().message);
                if (auto r = l->setPerformerNeutral(*performerNeutral); !r)
                    return fail(r.error().message);
                liu.emplace(std::move(*l));
            }
        }
    }
    std::vector<double> score;
    for (const auto &f : faps) score.push_back(expressiveness(f, targetFapus));
    std::vector<int> rows;
    if (wantSheet) rows = sheetRows(score, neutralRow, sheetRowCount);

    // ---- the follow report's meters (dlib afresh on every frame)
    std::optional<tools::FaceMeter> performerMeter, avatarMeter;
    std::optional<tools::FollowRecorder> follow;
    if (args.has("report")) {
        std::vector<double> scales = enrol.detectScales;
        if (targetFace.detectScale > 0) scales.insert(scales.begin(), targetFace.detectScale);
        performerMeter.emplace(*landmarker, std::vector<double>{1.0, 2.0});
        avatarMeter.emplace(*landmarker, scales);
        follow.emplace(*performerMeter, *avatarMeter);
        follow->setRest(static_cast<std::size_t>(neutralRow));
    }
    // ---- the texture report: every frame once more without the ratio (geometry-only; the
    // sheet's geometry synthesizer when --compare made one)
    std::optional<synth::Synthesizer> ownGeometry;
    synth::Synthesizer *textureGeometry = geometry ? &*geometry : nullptr;
    std::optional<tools::TextureRecorder> texture;
    if (args.has("report") && opts.method == synth::Method::Ftd) {
        if (!textureGeometry) {
            synth::SynthOptions go = opts;
            go.method = synth::Method::Geometry;
            auto g = synth::Synthesizer::create(*model, targetFace, go);
            if (!g) return fail(g.error().message);
            textureGeometry = &ownGeometry.emplace(std::move(*g));
        }
        texture.emplace(
            tools::faceRegions(targetFace.fps, targetFace.eyeDistance, targetFace.image.size()));
    }
    cv::Mat geometryFrame;

    // ---- frames
    auto sink = tools::FrameSink::open(args.get("out"), outFps, targetFace.image.size());
    if (!sink) return fail(sink.error().message);
    cv::Mat frame;
    cli::Progress bar("synthesis", static_cast<long>(faps.size()));
    double synthSeconds = 0;
    int turnsScaled = 0;
    double leastTurnScale = 1;
    std::vector<double> faceMean;  // mean intensity inside the face region, per frame
    std::vector<float>
        ratioSample;  // applied ratio values inside the face (every 4th pixel, every 5th frame)
    long ratioLow = 0, ratioHigh = 0, ratioCount = 0;
    const cv::Rect region = targetFace.region;
    std::map<int, cv::Mat> rowTarget, rowRatio;
    for (std::size_t i = 0; i < faps.size(); ++i) {
        const synth::PerformerFrame *cur =
            frameOf[i] >= 0 ? &performer[static_cast<std::size_t>(frameOf[i])] : nullptr;
        const auto t0 = std::chrono::steady_clock::now();
        if (auto r = synth->render(faps[i], frame, cur, heads[i]); !r) {
            return fail("frame " + std::to_string(i) + ": " + r.error().message);
        }
        synthSeconds +=
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        // Frames whose yaw and pitch the fold guard scaled down (TargetWarp::movedControl).
        if (synth->warp().turnScale() < 1)
            ++turnsScaled, leastTurnScale = std::min(leastTurnScale, synth->warp().turnScale());
        if (auto w = sink->write(frame); !w) return fail(w.error().message);
        if (follow && cur) {
            // What the synthesis asked of the avatar's geometry: its FPs where this frame put them.
            mpeg4::FeaturePoints asked;
            for (std::size_t k = 0; k < mpeg4::kFpCount; ++k) asked[k] = synth->lastControl()[k];
            // Where the face is lost, no performer frame: the pair stays out of r and gain.
            follow->add(driving->faceFound[i] ? cur->image : cv::Mat(), frame, grown(region, 0.5, frame.size()),
                        face::featuresOfFps(asked));
        }
        if (texture) {
            if (auto r = textureGeometry->render(faps[i], geometryFrame, cur, heads[i]); !r)
                return fail(r.error().message);
            texture->add(frame, geometryFrame, score[i]);
        }
        if (opts.method == synth::Method::Ftd && i % 5 == 0) {
            // What the limits do: the share of face pixels held at them, and the spread.
            const cv::Mat &r = synth->lastRatio();
            const float lo = static_cast<float>(opts.transfer.minRatio),
                        hi = static_cast<float>(opts.transfer.maxRatio);
            for (int k = 0; k < static_cast<int>(r.total() * r.channels()); ++k) {
                const float v = r.ptr<float>()[k];
                if (v == 1.0f) continue;  // outside the face
                ++ratioCount;
                ratioLow += v <= lo;
                ratioHigh += v >= hi;
                if (k % 4 == 0) ratioSample.push_back(v);
            }
        }
        cv::Mat grey;
        cv::cvtColor(frame(region), grey, cv::COLOR_BGR2GRAY);
        faceMean.push_back(cv::mean(grey)[0] / 255.0);
        if (std::find(rows.begin(), rows.end(), static_cast<int>(i)) != rows.end()) {
            rowTarget[static_cast<int>(i)] = frame(region).clone();
            if (compare && !synth->lastRatio().empty()) {
                // The applied ratio, grey at 1, white at 1.5 and above, black at 0.5 and below.
                cv::Mat v;
                synth->lastRatio().convertTo(v, CV_8U, 255.0, -127.5);
                rowRatio[static_cast<int>(i)] = v;
            }
        }
        bar.update(static_cast<long>(i + 1));
    }
    bar.finish();

    // ---- the sheet
    if (wantSheet) {
        std::vector<std::vector<cv::Mat>> cells;
        std::vector<std::string> titles, labels;
        if (performerNeutral) titles.push_back("performer");
        titles.push_back("performer re-synth.");
        titles.push_back(std::string("target (") + synth::toString(opts.method) + ")");
        if (!rowRatio.empty()) titles.push_back("ratio applied");
        if (geometry) titles.push_back("target (geometry)");
        if (liu) titles.push_back("target (liu)");
        for (int r : rows) {
            const auto ri = static_cast<std::size_t>(r);
            std::vector<cv::Mat> row;
            const synth::PerformerFrame *cur =
                frameOf[ri] >= 0 ? &performer[static_cast<std::size_t>(frameOf[ri])] : nullptr;
            if (performerNeutral) {
                const cv::Rect box = grown(fpBox(cur->fps), 0.35, cur->image.size());
                row.push_back(cur->image(box).clone());
            }
            auto s = self->render(faps[ri]);
            if (!s) return fail(s.error().message);
            row.push_back((*s)(selfView).clone());
            row.push_back(rowTarget[r]);
            if (!rowRatio.empty()) row.push_back(rowRatio[r]);
            if (geometry) {
                auto g = geometry->render(faps[ri]);
                if (!g) return fail(g.error().message);
                row.push_back((*g)(region).clone());
            }
            if (liu) {
                auto l = liu->render(faps[ri], cur);
                if (!l) return fail(l.error().message);
                row.push_back((*l)(region).clone());
            }
            const double aspect = static_cast<double>(region.height) / region.width;
            for (auto &c : row) c = letterbox(c, aspect);
            cells.push_back(std::move(row));
            labels.push_back((r == neutralRow ? "n. #" : "#") +
                             std::to_string(r));  // "n." the neutral
        }
        const double aspect = static_cast<double>(region.height) / region.width;
        const cv::Size cell(220, static_cast<int>(std::lround(220 * aspect)));
        const cv::Mat sheet = tools::contactSheet(cells, titles, labels, cell);
        if (!cv::imwrite(args.get("sheet"), sheet))
            return fail(args.get("sheet") + ": cannot write the sheet");
    }

    // ---- summary
    double flicker = 0;
    if (faceMean.size() > 2) {
        std::vector<double> d;
        for (std::size_t i = 1; i < faceMean.size(); ++i)
            d.push_back(faceMean[i] - faceMean[i - 1]);
        const double mean = std::accumulate(d.begin(), d.end(), 0.0) / d.size();
        for (double v : d) flicker += (v - mean) * (v - mean);
        flicker = std::sqrt(flicker / d.size());
    }
    json followSummary = nullptr;
    if (follow) {
        json about = {{"tool", "ftd-synth"},
                      {"performer", args.get("drive")},
                      {"target", targetPath},
                      {"model", args.get("model")},
                      {"method", synth::toString(opts.method)},
                      {"pose", args.get("pose")},
                      {"mouth_units", args.get("mouth-units")},
                      {"lid_units", args.get("lid-units")},
                      {"brow_units", args.get("brow-units")},
                      {"response", responseJson(opts.response)}};
        auto rep = follow->write(args.get("report"), about);
        if (!rep) return fail("--report: " + rep.error().message);
        followSummary = (*rep)["summary"];
        if (!args.isSet("json"))
            std::printf("follow report %s/follow.json\n%s", args.get("report").c_str(),
                        follow->table().c_str());
    }
    json textureSummary = nullptr;
    if (texture) {
        json about = {{"tool", "ftd-synth"},
                      {"performer", args.get("drive")},
                      {"target", targetPath},
                      {"model", args.get("model")}};
        auto rep = texture->write(args.get("report"), about);
        if (!rep) return fail("--report: " + rep.error().message);
        textureSummary = (*rep)["summary"];
        if (!args.isSet("json"))
            std::printf("texture report %s/texture.json\n%s", args.get("report").c_str(),
                        texture->table().c_str());
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    json ratioStats = nullptr;
    if (!ratioSample.empty()) {
        std::sort(ratioSample.begin(), ratioSample.end());
        auto pct = [&](double p) {
            return ratioSample[static_cast<std::size_t>(p * (ratioSample.size() - 1))];
        };
        ratioStats = {{"p0.5", pct(0.005)},
                      {"p5", pct(0.05)},
                      {"p50", pct(0.5)},
                      {"p95", pct(0.95)},
                      {"p99.5", pct(0.995)},
                      {"share_at_min", double(ratioLow) / ratioCount},
                      {"share_at_max", double(ratioHigh) / ratioCount}};
    }
    // The two faces' proportions the retargeting works from (synth::retargetedBySize): each face's
    // eye opening, mouth-nose and eye-nose separations per eye separation.
    auto proportions = [](const mpeg4::Fapus &u) {
        return json{{"eye_opening", u.irisd / u.es},
                    {"mouth_nose", u.mns / u.es},
                    {"eye_nose", u.ens / u.es}};
    };
    json units = {{"target", proportions(targetFapus)}, {"performer", nullptr}};
    if (args.has("drive")) {
        units["performer"] = proportions(performerFapus);
        // A unit FAP of each retargeted kind through the synthesiser's own retargeting.
        const std::size_t lid = *mpeg4::productFapIndex(19), jaw = *mpeg4::productFapIndex(3),
                          brow = *mpeg4::productFapIndex(31);
        mpeg4::FapVector one{};
        one[lid] = one[jaw] = one[brow] = 1;
        const auto f = synth::retargetedBySize(one, opts, performerFapus, targetFapus);
        units["lid_factor"] = f[lid];
        units["mouth_factor"] = f[jaw];
        units["brow_factor"] = f[brow];
    }
    // How a darkening texture deepens each channel (SynthOptions::portraitShading): BGR.
    json shadingJson = {{"mode", args.get("shading")}, {"bgr", nullptr}};
    if (opts.portraitShading) {
        const cv::Vec3f w = synth->shading();
        shadingJson["bgr"] = {w[0], w[1], w[2]};
    }
    json out = {{"model", args.get("model")},
                {"target", targetPath},
                {"method", synth::toString(opts.method)},
                {"ratio", synth::toString(opts.transfer.mode)},
                {"frames", sink->count()},
                {"fps", outFps},
                {"out", args.get("out")},
                {"target_eye_distance_px", targetFace.eyeDistance},
                {"target_enlarged", targetFace.enlarged},
                {"target_region", {region.x, region.y, region.width, region.height}},
                {"btemp_scale", synth->btempScale()},
                {"ms_per_frame", 1000 * synthSeconds / std::max<std::size_t>(1, faps.size())},
                {"face_intensity_flicker", flicker},
                {"head_turns_scaled", {{"frames", turnsScaled}, {"least_share", leastTurnScale}}},
                {"pose", args.has("drive") ? json(args.get("pose")) : json(nullptr)},
                {"pose_2d_frames", poseFallbacks},
                {"applied_ratio", ratioStats},
                {"seconds", seconds},
                {"follow", followSummary},
                {"texture", textureSummary},
                {"response", responseJson(opts.response)},
                {"units", units},
                {"shading", shadingJson},
                {"warnings", warnings}};
    for (const auto &w : warnings) std::cerr << "ftd-synth: warning: " << w << "\n";
    if (args.isSet("json")) {
        std::cout << out.dump(2) << "\n";
    } else {
        std::printf(
            "out         %s (%d frames at %.2f fps)\nmethod      %s, ratio %s\ntarget      %s: "
            "%.0f px "
            "between the pupils, region %dx%d at (%d,%d)\nsynthesis   %.2f ms per frame\nflicker   "
            "  "
            "%.4f (s.d. of the frame-to-frame change of mean face intensity)\nhead turn   %d "
            "frames "
            "scaled down against a fold (least share %.2f)\ntime        %.1f s\n",
            args.get("out").c_str(), sink->count(), outFps, synth::toString(opts.method),
            synth::toString(opts.transfer.mode), targetPath.c_str(), targetFace.eyeDistance,
            region.width, region.height, region.x, region.y,
            1000 * synthSeconds / std::max<std::size_t>(1, faps.size()), flicker, turnsScaled,
            leastTurnScale, seconds);
        if (args.has("drive"))
            std::printf("pose        %s (%d frames measured in 2D)\n", args.get("pose").c_str(),
                        poseFallbacks);
    }
    return 0;
}

int main(int argc, char **argv) {
    // Whatever a library throws on an input nobody tried ends as a message and status 1.
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        return fail(std::string("unexpected failure: ") + e.what());
    }
}
