// ftd-synth: drives a stored target face (any neutral portrait) with FAPs through an FTD model:
// the paper's real-time synthesis, and the geometry-only and Liu et al. baselines.
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <numeric>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "common/cli/cli.hpp"
#include "common/plot/plot.hpp"
#include "core/ftd/model.hpp"
#include "core/mpeg4/fap_ease.hpp"
#include "core/mpeg4/fap_file.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/mpeg4/fapu.hpp"
#include "core/mpeg4/head_pose.hpp"
#include "core/mpeg4/head_pose_3d.hpp"
#include "core/mpeg4/pose_free_faps.hpp"
#include "core/synth/skin.hpp"
#include "core/synth/synthesizer.hpp"
#include "drivers/files/file_io.hpp"
#include "drivers/files/image_file.hpp"
#include "tools/common/follow_report.hpp"
#include "tools/common/performer_clip.hpp"
#include "tools/common/texture_report.hpp"

using namespace ftd;
using nlohmann::json;

namespace {

constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

int fail(const std::string &msg, int code = kExitFailed) {
    std::cerr << "ftd-synth: " << msg << "\n";
    return code;
}

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

std::string extension(const std::string &path) {
    const auto slash = path.find_last_of('/');
    const auto dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    return lower(path.substr(dot));
}

bool isDirectory(const std::string &path) {
    struct stat st {};
    return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// Where the frames go: a video (cv::VideoWriter) or a folder of PNGs.
class FrameSink {
public:
    static Result<FrameSink> open(const std::string &path, double fps, cv::Size size) {
        FrameSink s;
        s.path_ = path;
        const std::string ext = extension(path);
        if (ext == ".mp4" || ext == ".avi" || ext == ".mkv" || ext == ".mov") {
            const int fourcc = ext == ".avi" ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G')
                                             : cv::VideoWriter::fourcc('m', 'p', '4', 'v');
            s.video_ = std::make_unique<cv::VideoWriter>(path, cv::CAP_FFMPEG, fourcc, fps, size);
            if (!s.video_->isOpened()) {
                return makeError(ErrorCode::IoError, path + ": cannot open for writing as a video");
            }
            return s;
        }
        if (!ext.empty() && !isDirectory(path)) {
            return makeError(ErrorCode::InvalidArgument,
                             path + ": --out must be a video (.mp4, .avi, .mkv, .mov) or a folder for PNGs");
        }
        if (::mkdir(path.c_str(), 0755) != 0 && errno != EEXIST) {
            return makeError(ErrorCode::IoError, path + ": cannot create the output folder", errno);
        }
        if (!isDirectory(path)) return makeError(ErrorCode::IoError, path + ": exists and is not a folder");
        return s;
    }
    Result<void> write(const cv::Mat &frame) {
        if (video_) {
            video_->write(frame);
        } else {
            char name[32];
            std::snprintf(name, sizeof name, "/frame_%06d.png", count_);
            if (!cv::imwrite(path_ + name, frame)) return makeError(ErrorCode::IoError, path_ + name + ": cannot write");
        }
        ++count_;
        return {};
    }
    int count() const { return count_; }

private:
    std::string path_;
    std::unique_ptr<cv::VideoWriter> video_;
    int count_ = 0;
};

// How far a FAP vector carries the face, in eye distances squared: ranks expressions.
double expressiveness(const mpeg4::FapVector &f, const mpeg4::Fapus &u) { return synth::expressionEnergy(f, u); }

// The neutral (least expressive, or given) and the most expressive frames, spread in time.
std::vector<int> sheetRows(const std::vector<double> &score, int neutral, int rows) {
    std::vector<int> out{neutral};
    const int n = static_cast<int>(score.size());
    const int gap = std::max(1, n / std::max(1, 2 * rows));
    std::vector<int> order(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return score[static_cast<std::size_t>(a)] > score[static_cast<std::size_t>(b)]; });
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
    return cv::Rect(r.x - dx, r.y - dy, r.width + 2 * dx, r.height + 2 * dy) & cv::Rect(cv::Point(0, 0), bounds);
}

cv::Rect fpBox(const mpeg4::FeaturePoints &f) {
    std::vector<cv::Point2f> p;
    for (const Point &q : f.points()) p.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
    return cv::boundingRect(p);
}

// The image padded (white) to the given height/width ratio, so the sheet does not stretch it.
cv::Mat letterbox(const cv::Mat &img, double aspect) {
    const int w = std::max(img.cols, static_cast<int>(std::lround(img.rows / aspect)));
    const int h = std::max(img.rows, static_cast<int>(std::lround(img.cols * aspect)));
    cv::Mat out;
    cv::copyMakeBorder(img, out, (h - img.rows) / 2, h - img.rows - (h - img.rows) / 2, (w - img.cols) / 2,
                       w - img.cols - (w - img.cols) / 2, cv::BORDER_CONSTANT, cv::Scalar::all(255));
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
    return std::shared_ptr<const texture::FtdModel>(std::make_shared<texture::FtdModel>(std::move(*m)));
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
    cli::Parser args(
        "ftd-synth", "--model M --target IMG (--faps F.fap | --drive VIDEO) --out OUT [options]",
        "Drives a neutral portrait with FAPs through an FTD model (the paper's synthesis): the FAPs\n"
        "predict an expression ratio image, which is applied to the portrait warped to the model's\n"
        "neutral shape, and the result is warped once to the portrait's new FPs and composited into\n"
        "it. FAPs come from a .fap file or from a performer video tracked frame by frame (dlib).\n"
        "OUT is a video (.mp4, .avi; at the input's frame rate) or a folder of PNGs. --sheet writes\n"
        "the paper's Fig. 6 as a grid: the neutral and the most expressive frames; columns the\n"
        "performer (with --drive), the performer's own texture re-synthesised, the target.\n\n"
        "exit status: 0 frames written, 1 synthesis failed (message says why), 2 bad command line.");
    args.option("model", "MODEL", "the FTD model (ftd-train)");
    args.option("target", "IMAGE", "the portrait to drive (a neutral, frontal face)");
    args.option("target-points", "FILE", "the target's 32 FPs (CSV or JSON as ftd-train --annotations; first row) instead of dlib");
    args.option("face", "N", "which face when the portrait has several, numbered from 0 = the largest (default: 0)");
    args.option("detect-scale", "S", "run the face detector at this scale only (default: 1, then 0.5, then 2)");
    args.option("faps", "FILE", "drive with a .fap file");
    args.option("drive", "VIDEO", "drive with a performer video (FPs by dlib on every frame)");
    args.option("pose", "3d|3d-rigid|2d",
                "with --drive: how the performer's head pose is taken out of the FAPs: the tracker's 3D mean\n"
                "face with the landmarks' turn slide (as the live tracker), the 3D mean face alone, or the\n"
                "2D similarity to the neutral (roll only)", "3d");
    args.option(
        "fov", "DEG",
        "with --drive and a 3D --pose: the performer camera's horizontal field of view, for the\n"
        "perspective correction of a turning head (0: none)",
        cli::formatDefault(mpeg4::kDefaultHorizontalFovDegrees));
    args.option("neutral-frame", "N", "the performer's neutral frame (default: frame 0, or a better one when 0 is not neutral)");
    args.option("first-frames", "N", "use only the first N frames of the input");
    args.option("stride", "N", "use every N-th frame of the driving video", "1");
    args.option("out", "OUT", "a video file (.mp4, .avi) or a folder for PNG frames");
    args.option("sheet", "PNG", "write the Fig. 6 contact sheet here");
    args.option("report", "DIR", "with --drive: the follow report (follow.json, follow.png, follow_sheet.png) and, for\n"
                "the ftd method, the texture report (texture.json, texture.png: FTD vs geometry-only per\n"
                "region, expressive vs calm frames); the follow report has dlib run afresh on\n"
                "every performer and avatar frame, r and gain per feature (eyes, brows, mouth, jaw, roll)");
    args.option("sheet-rows", "N", "rows of the sheet (the neutral and N-1 expressive frames)", "7");
    args.flag("compare", "add geometry-only and (with --drive) Liu columns to the sheet");
    args.option("method", "ftd|geometry|liu", "FTD, geometry-only warping, or Liu et al.'s ratio mapping (needs --drive)", "ftd");
    args.option("ratio", "luma|colour|raw", "how the ratio is applied: one luminance ratio, a gain-normalised ratio per channel, or untouched", "luma");
    args.option("ratio-blur", "PX", "Gaussian smoothing of the ratio, px at model-crop resolution", "2");
    args.option("ratio-limits", "LO,HI", "limits of the applied ratio", "0.5,2");
    args.flag("no-gain", "do not normalise the ratio's global gain");
    args.option("ratio-broad", "F", "take out of the ratio what varies over more than F eye distances (the\n"
                "performer's lighting; 0 keeps it)", "0.12");
    args.option("texture-gain", "G", "the texture's strength: the ratio's deviation from 1 times G",
                "2.5");
    args.option("texture-gate", "LO,HI", "the texture fades in with the expression's energy between LO and HI\n"
                "(sum of squared FAP displacements in eye distances; 0,0: no gate)", "0.02,0.1");
    args.option("texture-gate-by", "region|face", "region: the forehead's gate also opens with the brows' own energy, the\n"
                "eyes' with the brows' or the lids' (frowns, squints); face: one gate for the whole face", "region");
    args.flag("no-rest", "do not divide the ratio by the model's prediction at rest (zero FAPs): the\n"
              "model's bias then shows on a calm face");
    args.option("eye-margin", "F", "ratio-free margin around the eyes, in eye distances", "0.1");
    args.option("mouth-margin", "F", "ratio-free margin around the mouth interior, in eye distances", "0.06");
    args.option("skin", "LO,HI", "the ratio fades out where the performer's neutral is darker than these fractions of its median (hair, brows); 0 disables", "0.55,0.75");
    args.option("hair-margin", "F",
                "above the brows, the ratio also fades out within F eye distances of the\n"
                "performer's hair (a fringe's moving edge); 0 disables",
                "0.3");
    args.option("edge-margin", "F", "the ratio fades in from the face outline over this many eye distances", "0.2");
    args.option("shading", "portrait|grey",
                "where the texture darkens the portrait: portrait: each channel as the\n"
                "portrait's own shadows darken its skin (their hue); grey: the three alike",
                "portrait");
    args.flag("no-mouth", "do not draw the cavity of an opened mouth");
    args.flag("no-lids", "do not draw the lid over a closing eye");
    args.option("response", "auto|off", "auto: measure at enrolment how much of each FAP group's movement\n"
                "(brows, mouth width, corners, lips, jaw) dlib reads back off this portrait's\n"
                "renders, and move its mesh by the inverse (1-1.5x), so the avatar's features\n"
                "move as far as the performer's; off: the FAPs as given", "auto");
    args.option(
        "mouth-units", "face|mns",
        "with --drive: face: the jaw and the lips move the portrait by the\n"
        "performer's movement times the ratio of the two faces' eye separations (its size);\n"
        "mns: in the portrait's own mouth-nose separation, as MPEG-4 (--faps always does)",
        "face");
    args.option(
        "lid-units", "face|irisd",
        "with --drive: face: a portrait whose eyes are narrower, for its size, than the\n"
        "performer's moves its lids by the performer's movement times the ratio of the two\n"
        "faces' eye separations, never past shut; irisd: in each face's own eye opening,\n"
        "as MPEG-4 (--faps always does)",
        "face");
    args.option("feather", "F", "composite feather, in eye distances", "0.05");
    args.option("head-roll", "DEG", "the avatar's head tilts with the performer's, up to DEG degrees (0: never)", "12");
    args.option("head-yaw", "DEG", "the avatar's head turns left and right with the performer's (FAP 49, the\n"
                "3D mean face's measure), up to DEG degrees (0: never)", "15");
    args.option("head-pitch", "DEG", "the avatar's head nods with the performer's (FAP 48), up to DEG degrees\n"
                "(0: never)", "10");
    args.option("oversample", "F", "Btemp resolution over the target's own", "2");
    args.option("fps", "F", "frame rate of an output video (default: the input's)");
    args.option("landmarks", "PATH", "dlib's 68-point shape predictor", "/usr/share/dlib/shape_predictor_68_face_landmarks.dat");
    args.flag("json", "print the summary as JSON on stdout");
    args.option("max-target-megapixels", "N", "refuse a larger target (read from its header, before decoding)", "40");
    args.option("max-model-mb", "N", "refuse a larger model (read from its header, before loading)", "512");
    int code = 0;
    if (!args.parse(argc, argv, code)) return code;

    // ---- the command line
    if (!args.has("model") || !args.has("target") || !args.has("out")) {
        return fail("--model, --target and --out are required (see ftd-synth --help)", kExitUsage);
    }
    if (args.has("faps") == args.has("drive")) return fail("give exactly one of --faps and --drive", kExitUsage);
    synth::SynthOptions opts;
    synth::EnrolOptions enrol;
    int sheetRowCount = 7, firstFrames = 0, stride = 1;
    mpeg4::PoseRemoval poseRemoval = mpeg4::PoseRemoval::MeanFace3dSlide;
    double fovDegrees = 0.0;
    int poseFallbacks = 0;  // --drive frames a 3D --pose measured in 2D (no landmarks, turned too far)
    std::optional<int> neutralFrame;
    double outFps = 0;
    drivers::ImageLimits targetLimits;
    targetLimits.raisedBy = "--max-target-megapixels";
    long maxModelMb = 512;
    try {
        targetLimits.maxPixels = args.getInt("max-target-megapixels", 1, 1000) * 1'000'000;
        maxModelMb = args.getInt("max-model-mb", 1, 16384);
        auto method = synth::parseMethod(args.get("method"));
        if (!method) throw std::runtime_error("--method: " + method.error().message);
        opts.method = *method;
        auto mode = synth::parseRatioMode(args.get("ratio"));
        if (!mode) throw std::runtime_error("--ratio: " + mode.error().message);
        opts.transfer.mode = *mode;
        opts.transfer.blurSigma = args.getDouble("ratio-blur", 0, 50);
        double lo = 0, hi = 0;
        char comma = 0, extra = 0;
        const std::string lim = args.get("ratio-limits");
        if (std::sscanf(lim.c_str(), "%lf%c%lf%c", &lo, &comma, &hi, &extra) != 3 || comma != ',' ||
            !(lo > 0 && lo <= 1 && hi >= 1 && hi <= 16)) {
            throw std::runtime_error("--ratio-limits: expected LO,HI with 0 < LO <= 1 <= HI <= 16, got '" + lim + "'");
        }
        opts.transfer.minRatio = lo;
        opts.transfer.maxRatio = hi;
        opts.transfer.normaliseGain = !args.isSet("no-gain");
        opts.transfer.restIsOne = !args.isSet("no-rest");
        opts.transfer.broadSigma = args.getDouble("ratio-broad", 0, 2);
        opts.transfer.textureGain = args.getDouble("texture-gain", 0, 4);
        {
            double glo = 0, ghi = 0;
            char gc = 0, gx = 0;
            const std::string gate = args.get("texture-gate");
            if (std::sscanf(gate.c_str(), "%lf%c%lf%c", &glo, &gc, &ghi, &gx) != 3 || gc != ',' || !(glo >= 0 && ghi >= 0 && ghi <= 10)) {
                throw std::runtime_error("--texture-gate: expected LO,HI with 0 <= LO, HI <= 10, got '" + gate + "'");
            }
            opts.transfer.gateLow = glo;
            opts.transfer.gateHigh = ghi;
            const std::string by = args.get("texture-gate-by");
            if (by != "region" && by != "face") {
                throw std::runtime_error("--texture-gate-by: expected 'region' or 'face', got '" + by + "'");
            }
            opts.transfer.gatePerRegion = by == "region";
        }
        opts.transfer.eyeMargin = args.getDouble("eye-margin", 0, 0.9);
        opts.transfer.mouthMargin = args.getDouble("mouth-margin", 0, 0.9);
        opts.transfer.edgeMargin = args.getDouble("edge-margin", 0, 0.9);
        opts.transfer.hairMargin = args.getDouble("hair-margin", 0, 0.9);
        const std::string skin = args.get("skin");
        if (skin == "0") {
            opts.transfer.skinLow = opts.transfer.skinHigh = 0;
        } else if (std::sscanf(skin.c_str(), "%lf%c%lf%c", &lo, &comma, &hi, &extra) != 3 || comma != ',' ||
                   !(lo >= 0 && hi >= lo && hi < 1)) {
            throw std::runtime_error("--skin: expected LO,HI with 0 <= LO <= HI < 1, or 0, got '" + skin + "'");
        } else {
            opts.transfer.skinLow = lo;
            opts.transfer.skinHigh = hi;
        }
        opts.mouthCavity = !args.isSet("no-mouth");
        opts.eyeLids = !args.isSet("no-lids");
        if (args.get("shading") != "portrait" && args.get("shading") != "grey") {
            return fail("--shading: '" + args.get("shading") + "' is not portrait or grey",
                        kExitUsage);
        }
        opts.portraitShading = args.get("shading") == "portrait";
        if (args.get("response") != "auto" && args.get("response") != "off") {
            return fail("--response: '" + args.get("response") + "' is not auto or off", kExitUsage);
        }
        if (args.get("mouth-units") != "face" && args.get("mouth-units") != "mns") {
            return fail("--mouth-units: '" + args.get("mouth-units") + "' is not face or mns",
                        kExitUsage);
        }
        opts.mouthByEyeSeparation = args.get("mouth-units") == "face";
        if (args.get("lid-units") != "face" && args.get("lid-units") != "irisd") {
            return fail("--lid-units: '" + args.get("lid-units") + "' is not face or irisd",
                        kExitUsage);
        }
        opts.lidsByEyeSeparation = args.get("lid-units") == "face";
        opts.featherSigma = args.getDouble("feather", 0, 0.5);
        opts.maxRollDegrees = args.getDouble("head-roll", 0, 30);
        opts.maxYawDegrees = args.getDouble("head-yaw", 0, 30);
        opts.maxPitchDegrees = args.getDouble("head-pitch", 0, 30);
        opts.oversample = args.getDouble("oversample", 0.25, 4);
        if (args.has("face")) enrol.face = static_cast<int>(args.getInt("face", 0, 1000));
        if (args.has("detect-scale")) enrol.detectScales = {args.getDouble("detect-scale", 0.05, 4)};
        sheetRowCount = static_cast<int>(args.getInt("sheet-rows", 1, 40));
        if (args.has("first-frames")) firstFrames = static_cast<int>(args.getInt("first-frames", 1, 100'000'000));
        stride = static_cast<int>(args.getInt("stride", 1, 1000));
        if (args.has("neutral-frame")) neutralFrame = static_cast<int>(args.getInt("neutral-frame", 0, 100'000'000));
        if (args.has("fps")) outFps = args.getDouble("fps", 0.1, 1000);
        auto pose = mpeg4::parsePoseRemoval(args.get("pose"));
        if (!pose) throw std::runtime_error("--pose: " + pose.error().message);
        poseRemoval = *pose;
        fovDegrees = args.getDouble("fov", 0, mpeg4::kMaxHorizontalFovDegrees);
    } catch (const std::exception &e) {
        return fail(e.what(), kExitUsage);
    }
    if (args.has("report") && !args.has("drive")) {
        return fail("--report compares the avatar with the performer's video: it needs --drive VIDEO", kExitUsage);
    }
    if (opts.method == synth::Method::Liu && !args.has("drive")) {
        return fail("--method liu needs the performer's frames: use --drive VIDEO", kExitUsage);
    }
    {
        const std::string out = args.get("out"), ext = extension(out);
        if (!ext.empty() && ext != ".mp4" && ext != ".avi" && ext != ".mkv" && ext != ".mov" && !isDirectory(out)) {
            return fail("--out " + out + ": expected a video (.mp4, .avi, .mkv, .mov) or a folder for PNGs", kExitUsage);
        }
    }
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
        if (lm) landmarker.emplace(std::move(*lm));
        else if (needDlib) return fail(lm.error().message);
        else warnings.push_back("--response auto: " + lm.error().message + "; driven without response gains");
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
            warnings.push_back(targetPath + ": " + gains.error().message + "; driven without response gains");
        } else {
            opts.response = *gains;
            if (!args.isSet("json")) {
                std::printf("response    %s (%.2f s)\n", gains->describe().c_str(),
                            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            }
        }
    }

    // ---- the FAPs (and, with --drive, the performer's frames)
    std::vector<mpeg4::FapVector> faps;
    std::vector<synth::HeadPose> heads;  // per output frame: the head's roll, yaw and pitch
    std::vector<int> frameOf;  // per output frame: index into performer frames (drive), or -1
    std::vector<synth::PerformerFrame> performer;
    std::optional<synth::PerformerFrame> performerNeutral;
    mpeg4::Fapus performerFapus{};
    double inFps = 25;
    int neutralRow = 0;
    if (!target->otherFaces.empty() && !args.has("face")) warnings.push_back(targetPath + ": " + target->otherFaces);
    if (args.has("faps")) {
        std::ifstream in(args.get("faps"));
        if (!in) return fail(args.get("faps") + ": cannot open");
        auto seq = mpeg4::readFap(in, args.get("faps"));
        if (!seq) return fail(seq.error().message);
        if (seq->frames.empty()) return fail(args.get("faps") + ": no frames");
        inFps = seq->fps;
        for (const auto &f : seq->frames) {
            if (firstFrames > 0 && static_cast<int>(faps.size()) >= firstFrames) break;
            faps.push_back(mpeg4::toFapVector(f));
            // FAPs 48-50 (head pitch, yaw, roll) at 47-49.
            heads.push_back(synth::HeadPose::fromFaps(f.mask[47] ? f.values[47] : 0.0, f.mask[48] ? f.values[48] : 0.0,
                                                      f.mask[49] ? f.values[49] : 0.0));
            frameOf.push_back(-1);
        }
        double best = 1e300;
        for (std::size_t i = 0; i < faps.size(); ++i) {
            const double e = expressiveness(faps[i], targetFapus);
            if (e < best) best = e, neutralRow = static_cast<int>(i);
        }
    } else {
        tools::ClipOptions co;
        co.maxFrames = 100'000'000;
        co.stride = stride;
        co.firstFrames = firstFrames;
        co.neutralFrame = neutralFrame;
        auto clip = tools::loadPerformerClip(args.get("drive"), co, &*landmarker);
        if (!clip) return fail(clip.error().message);
        for (const auto &w : clip->warnings) warnings.push_back(w);
        inFps = clip->fps / stride;
        auto fapus = mpeg4::measureFapus(clip->neutral.fps);
        if (!fapus) return fail(args.get("drive") + ": the neutral frame: " + fapus.error().message);
        performerFapus = *fapus;
        performerNeutral = synth::PerformerFrame{clip->neutral.image, clip->neutral.fps};
        // One output frame per decoded frame: where the face is gone the avatar eases from the
        // last FAPs to rest, as the daemon's does (mpeg4::FapEaser, 0.5 s), to the clip's end.
        const int last = std::max(clip->frames.back().index, clip->lastDecoded);
        std::size_t next = 0;
        mpeg4::FapVector held{};
        synth::HeadPose heldHead;
        // The FAPs with the head's pose taken out (--pose), and the head's 3D pose (the
        // tracker's mean face) relative to the neutral frame's, from dlib's landmarks; without
        // them (annotations) the 2D roll alone.
        auto landmarksOf = [&](int index) -> const mpeg4::IbugLandmarks * {
            const auto it = clip->landmarks.find(index);
            return it == clip->landmarks.end() ? nullptr : &it->second;
        };
        auto measure = mpeg4::PoseFreeFapMeasure::create(
            clip->neutral.fps, landmarksOf(clip->neutral.index), poseRemoval,
            mpeg4::focalLengthPx(clip->neutral.image.cols, fovDegrees));
        if (!measure) return fail(args.get("drive") + ": the neutral frame: " + measure.error().message);
        const auto &neutralPose = measure->neutralPose();
        int heldFrame = -1;
        mpeg4::FapEaser easer(0.5);
        bool easing = false;
        double easeStart = 0;
        for (int k = clip->frames.front().index; k <= last; k += stride) {
            bool found = false;
            while (next < clip->frames.size() && clip->frames[next].index < k) ++next;
            if (next < clip->frames.size() && clip->frames[next].index == k) {
                const auto &f = clip->frames[next];
                if (auto m = measure->measure(f.fps, landmarksOf(f.index)); m) {
                    poseFallbacks += poseRemoval != mpeg4::PoseRemoval::Similarity2d && !m->frontal;
                    held = m->faps;
                    heldHead = synth::HeadPose::fromHeadRollFap(m->headRollFap);
                    if (neutralPose && m->pose) {
                        heldHead = {m->pose->roll - neutralPose->roll, m->pose->yaw - neutralPose->yaw,
                                    m->pose->pitch - neutralPose->pitch};
                    }
                    performer.push_back({f.image, f.fps, performerFapus});
                    heldFrame = static_cast<int>(performer.size()) - 1;
                    found = true;
                }
                if (f.index == clip->neutral.index) neutralRow = static_cast<int>(faps.size());
            }
            if (heldFrame < 0) continue;
            const double t = k / clip->fps;
            if (!found && !easing) easer.start(held, t), easeStart = t;
            easing = !found;
            faps.push_back(easing ? easer.at(t) : held);
            // The head comes to the front and upright over the same half second.
            const double share = easing ? std::max(0.0, 1.0 - (t - easeStart) / 0.5) : 1.0;
            heads.push_back({share * heldHead.roll, share * heldHead.yaw, share * heldHead.pitch});
            frameOf.push_back(heldFrame);
        }
        if (faps.empty()) return fail(args.get("drive") + ": no frame with a usable face");
    }
    if (outFps <= 0) outFps = inFps;

    // ---- synthesizers: the target, and for the sheet the performer's own texture
    const synth::TargetFace targetFace = *target;
    auto synth = synth::Synthesizer::create(*model, *target, opts);
    if (!synth) return fail(synth.error().message);
    if (performerNeutral && opts.method == synth::Method::Liu) {
        if (auto r = synth->setPerformerNeutral(*performerNeutral); !r) return fail(r.error().message);
    }
    const bool wantSheet = args.has("sheet");
    std::optional<synth::Synthesizer> self, geometry, liu;
    cv::Rect selfView;
    if (wantSheet) {
        const texture::FtdModel &m = **model;
        synth::EnrolOptions selfEnrol;
        selfEnrol.minEyeDistance = 0;
        // The crop ends just below the chin: padded so that a dropping jaw has room.
        const int padX = m.neutralCrop.cols / 6, padTop = m.neutralCrop.rows / 10, padBottom = m.neutralCrop.rows / 3;
        cv::Mat padded;
        cv::copyMakeBorder(m.neutralCrop, padded, padTop, padBottom, padX, padX, cv::BORDER_REPLICATE);
        mpeg4::FeaturePoints selfFps = m.neutralFps();
        for (auto &p : selfFps.points()) p += Point{static_cast<double>(padX), static_cast<double>(padTop)};
        auto selfTarget = synth::enrolTarget(padded, selfFps, selfEnrol);
        // On the sheet: the crop itself and a little below the chin, not the padding.
        selfView = cv::Rect(padX, padTop, m.neutralCrop.cols, m.neutralCrop.rows + m.neutralCrop.rows / 8);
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
                if (auto r = l->setPerformerNeutral(*performerNeutral); !r) return fail(r.error().message);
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
        texture.emplace(tools::faceRegions(targetFace.fps, targetFace.eyeDistance, targetFace.image.size()));
    }
    cv::Mat geometryFrame;

    // ---- frames
    auto sink = FrameSink::open(args.get("out"), outFps, targetFace.image.size());
    if (!sink) return fail(sink.error().message);
    cv::Mat frame;
    cli::Progress bar("synthesis", static_cast<long>(faps.size()));
    double synthSeconds = 0;
    int turnsScaled = 0;
    double leastTurnScale = 1;
    std::vector<double> faceMean;  // mean intensity inside the face region, per frame
    std::vector<float> ratioSample;  // applied ratio values inside the face (every 4th pixel, every 5th frame)
    long ratioLow = 0, ratioHigh = 0, ratioCount = 0;
    const cv::Rect region = targetFace.region;
    std::map<int, cv::Mat> rowTarget, rowRatio;
    for (std::size_t i = 0; i < faps.size(); ++i) {
        const synth::PerformerFrame *cur = frameOf[i] >= 0 ? &performer[static_cast<std::size_t>(frameOf[i])] : nullptr;
        const auto t0 = std::chrono::steady_clock::now();
        if (auto r = synth->render(faps[i], frame, cur, heads[i]); !r) {
            return fail("frame " + std::to_string(i) + ": " + r.error().message);
        }
        synthSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        // Frames whose yaw and pitch the fold guard scaled down (TargetWarp::movedControl).
        if (synth->warp().turnScale() < 1) ++turnsScaled, leastTurnScale = std::min(leastTurnScale, synth->warp().turnScale());
        if (auto w = sink->write(frame); !w) return fail(w.error().message);
        if (follow && cur) {
            // What the synthesis asked of the avatar's geometry: its FPs where this frame put them.
            mpeg4::FeaturePoints asked;
            for (std::size_t k = 0; k < mpeg4::kFpCount; ++k) asked[k] = synth->lastControl()[k];
            follow->add(cur->image, frame, grown(region, 0.5, frame.size()), face::featuresOfFps(asked));
        }
        if (texture) {
            if (auto r = textureGeometry->render(faps[i], geometryFrame, cur, heads[i]); !r) return fail(r.error().message);
            texture->add(frame, geometryFrame, score[i]);
        }
        if (opts.method == synth::Method::Ftd && i % 5 == 0) {
            // What the limits do: the share of face pixels held at them, and the spread.
            const cv::Mat &r = synth->lastRatio();
            const float lo = static_cast<float>(opts.transfer.minRatio), hi = static_cast<float>(opts.transfer.maxRatio);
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
            const synth::PerformerFrame *cur = frameOf[ri] >= 0 ? &performer[static_cast<std::size_t>(frameOf[ri])] : nullptr;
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
            labels.push_back((r == neutralRow ? "n. #" : "#") + std::to_string(r));  // "n." the neutral
        }
        const double aspect = static_cast<double>(region.height) / region.width;
        const cv::Size cell(220, static_cast<int>(std::lround(220 * aspect)));
        const cv::Mat sheet = tools::contactSheet(cells, titles, labels, cell);
        if (!cv::imwrite(args.get("sheet"), sheet)) return fail(args.get("sheet") + ": cannot write the sheet");
    }

    // ---- summary
    double flicker = 0;
    if (faceMean.size() > 2) {
        std::vector<double> d;
        for (std::size_t i = 1; i < faceMean.size(); ++i) d.push_back(faceMean[i] - faceMean[i - 1]);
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
                      {"response", responseJson(opts.response)}};
        auto rep = follow->write(args.get("report"), about);
        if (!rep) return fail("--report: " + rep.error().message);
        followSummary = (*rep)["summary"];
        if (!args.isSet("json")) std::printf("follow report %s/follow.json\n%s", args.get("report").c_str(), follow->table().c_str());
    }
    json textureSummary = nullptr;
    if (texture) {
        json about = {{"tool", "ftd-synth"}, {"performer", args.get("drive")}, {"target", targetPath},
                      {"model", args.get("model")}};
        auto rep = texture->write(args.get("report"), about);
        if (!rep) return fail("--report: " + rep.error().message);
        textureSummary = (*rep)["summary"];
        if (!args.isSet("json")) std::printf("texture report %s/texture.json\n%s", args.get("report").c_str(), texture->table().c_str());
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    json ratioStats = nullptr;
    if (!ratioSample.empty()) {
        std::sort(ratioSample.begin(), ratioSample.end());
        auto pct = [&](double p) { return ratioSample[static_cast<std::size_t>(p * (ratioSample.size() - 1))]; };
        ratioStats = {{"p0.5", pct(0.005)}, {"p5", pct(0.05)}, {"p50", pct(0.5)}, {"p95", pct(0.95)}, {"p99.5", pct(0.995)},
                      {"share_at_min", double(ratioLow) / ratioCount}, {"share_at_max", double(ratioHigh) / ratioCount}};
    }
    // The two faces' proportions the retargeting works from (mnsByEyeSeparation,
    // lidsByEyeSeparation): each face's eye opening and mouth-nose separation per eye separation.
    auto proportions = [](const mpeg4::Fapus &u) {
        return json{{"eye_opening", u.irisd / u.es}, {"mouth_nose", u.mns / u.es}};
    };
    json units = {{"target", proportions(targetFapus)}, {"performer", nullptr}};
    if (args.has("drive")) {
        units["performer"] = proportions(performerFapus);
        mpeg4::FapVector one{};
        one[*mpeg4::productFapIndex(19)] = one[*mpeg4::productFapIndex(3)] = 1;
        const auto lids = opts.lidsByEyeSeparation
                              ? mpeg4::lidsByEyeSeparation(one, performerFapus, targetFapus)
                              : one;
        const auto mouth = opts.mouthByEyeSeparation
                               ? mpeg4::mnsByEyeSeparation(one, performerFapus, targetFapus)
                               : one;
        units["lid_factor"] = lids[*mpeg4::productFapIndex(19)];
        units["mouth_factor"] = mouth[*mpeg4::productFapIndex(3)];
    }
    // How a darkening texture deepens each channel (SynthOptions::portraitShading): BGR.
    json shadingJson = {{"mode", args.get("shading")}, {"bgr", nullptr}};
    if (opts.portraitShading) {
        const cv::Vec3f w = synth::skinShading(targetFace.image, targetFace.fps);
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
        std::printf("out         %s (%d frames at %.2f fps)\nmethod      %s, ratio %s\ntarget      %s: %.0f px "
                    "between the pupils, region %dx%d at (%d,%d)\nsynthesis   %.2f ms per frame\nflicker     "
                    "%.4f (s.d. of the frame-to-frame change of mean face intensity)\nhead turn   %d frames "
                    "scaled down against a fold (least share %.2f)\ntime        %.1f s\n",
                    args.get("out").c_str(), sink->count(), outFps, synth::toString(opts.method),
                    synth::toString(opts.transfer.mode), targetPath.c_str(), targetFace.eyeDistance, region.width,
                    region.height, region.x, region.y, 1000 * synthSeconds / std::max<std::size_t>(1, faps.size()),
                    flicker, turnsScaled, leastTurnScale, seconds);
        if (args.has("drive")) std::printf("pose        %s (%d frames measured in 2D)\n", args.get("pose").c_str(), poseFallbacks);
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
