// ftd-mean-face: the 3D mean face of the head-pose model (core/mpeg4/head_pose_3d.hpp), made
// from clips: the live tracker (2D pose, so the model does not feed on itself) gives dlib's 68
// landmarks on every well-tracked frame, and rigid factorisation turns one in --every of them
// into one 3D shape; the same views, clip by clip, then give each landmark's turn slide
// (learnTurnSlide). Writes the C++ tables core/mpeg4/mean_face_3d.cpp and prints how well the
// fitted shape explains the views it came from.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/videoio.hpp>

#include "core/face/face_landmarker.hpp"
#include "core/mpeg4/head_pose_3d.hpp"
#include "core/track/face_tracker.hpp"
#include "drivers/files/file_io.hpp"
#include "common/cli/cli.hpp"

using namespace ftd;

namespace {

int run(int argc, char **argv) {
    cli::Parser args("ftd-mean-face", "--out mean_face_3d.cpp CLIP...",
                     "Makes the 3D mean face of the head-pose model by rigid factorisation of the "
                     "68 landmarks\ntracked on the clips, and how each landmark slides as the head turns, and "
                     "writes both as C++ tables.\nEach clip should be one person (the slide is learned "
                     "per clip, each clip weighing alike).");
    args.option("out", "FILE.cpp", "the table to write (core/mpeg4/mean_face_3d.cpp)");
    args.option("every", "N", "take one well-tracked frame in N", "3");
    args.option("model", "PATH", "dlib's 68-point shape predictor", FTD_DLIB_LANDMARKS);
    args.option("fov", "DEG",
                "the clips' cameras' horizontal field of view, for the slide's perspective "
                "correction (0: none; default: the tracker's)",
                cli::formatDefault(mpeg4::kDefaultHorizontalFovDegrees));
    int code = 0;
    if (!args.parse(argc, argv, code)) return code;
    const std::vector<std::string> clips = args.positionals();
    if (!args.has("out") || clips.empty()) {
        std::cerr << "ftd-mean-face: --out and at least one clip are required (see --help)\n";
        return 2;
    }
    long every = 3;
    double fov = 0.0;
    try {
        every = args.getInt("every", 1, 1000);
        fov = args.getDouble("fov", 0.0, mpeg4::kMaxHorizontalFovDegrees);
    } catch (const std::exception &e) {
        std::cerr << "ftd-mean-face: " << e.what() << "\n";
        return 2;
    }
    std::ifstream model(args.get("model"), std::ios::binary);
    if (!model) {
        std::cerr << "ftd-mean-face: --model: cannot read '" << args.get("model") << "'\n";
        return 1;
    }
    auto landmarker = face::FaceLandmarker::create(model, args.get("model"));
    if (!landmarker) {
        std::cerr << "ftd-mean-face: " << landmarker.error().message << "\n";
        return 1;
    }
    std::vector<mpeg4::IbugLandmarks> views;
    std::vector<std::vector<mpeg4::IbugLandmarks>> perClip;  // the same views, a list per clip
    std::vector<double> focalPx;                             // each clip's camera
    std::ostringstream sources;
    for (const std::string &path : clips) {
        cv::VideoCapture cap(path);
        if (!cap.isOpened()) {
            std::cerr << "ftd-mean-face: cannot read the clip '" << path << "'\n";
            return 1;
        }
        const double fps = cap.get(cv::CAP_PROP_FPS) > 0 ? cap.get(cv::CAP_PROP_FPS) : 25.0;
        track::TrackerConfig config;
        config.pose.model = track::PoseModel::Similarity2d;
        track::FaceTracker tracker(*landmarker, config);
        cv::Mat frame;
        long n = 0, good = 0, taken = 0;
        perClip.emplace_back();
        focalPx.push_back(mpeg4::focalLengthPx(cap.get(cv::CAP_PROP_FRAME_WIDTH), fov));
        while (cap.read(frame)) {
            auto r = tracker.process(frame, n / fps);
            ++n;
            if (!r || r->state != track::TrackState::Tracking) continue;
            if (good++ % every == 0) {
                views.push_back(r->landmarks);
                perClip.back().push_back(r->landmarks);
                ++taken;
            }
        }
        std::printf("%s: %ld frames, %ld well tracked, %ld views\n", path.c_str(), n, good, taken);
        sources << "//   " << path.substr(path.find_last_of('/') + 1) << ": " << taken << " views\n";
    }
    auto face = mpeg4::factoriseMeanFace(views);
    if (!face) {
        std::cerr << "ftd-mean-face: " << face.error().message << "\n";
        return 1;
    }
    // How well one rigid shape explains the views: the pose fit's residual on the rigid points.
    std::vector<double> res, yaw, pitch;
    for (const auto &v : views) {
        auto p = mpeg4::fitHeadPose3d(v, *face);
        if (!p) continue;
        res.push_back(p->residual);
        yaw.push_back(std::abs(p->yaw) * 180 / 3.14159265358979323846);
        pitch.push_back(std::abs(p->pitch) * 180 / 3.14159265358979323846);
    }
    auto pct = [](std::vector<double> v, double q) {
        std::sort(v.begin(), v.end());
        return v.empty() ? NAN : v[static_cast<std::size_t>(q * (v.size() - 1))];
    };
    std::printf("%zu views: rigid residual median %.2f, p95 %.2f (eye corners 100 apart); "
                "|yaw| p50 %.1f p95 %.1f deg, |pitch| p50 %.1f p95 %.1f deg\n",
                views.size(), pct(res, 0.5), pct(res, 0.95), pct(yaw, 0.5), pct(yaw, 0.95),
                pct(pitch, 0.5), pct(pitch, 0.95));

    auto slide = mpeg4::learnTurnSlide(perClip, *face, focalPx);
    if (!slide) {
        std::cerr << "ftd-mean-face: " << slide.error().message << "\n";
        return 1;
    }
    double largest = 0.0;
    int largestAt = 0;
    for (std::size_t i = 0; i < slide->size(); ++i) {
        const double m = std::hypot((*slide)[i].x, (*slide)[i].y);
        if (m > largest) {
            largest = m;
            largestAt = static_cast<int>(i);
        }
    }
    std::printf("turn slide: largest at landmark %d, %.1f per unit tan(yaw) (eye corners 100 apart)\n",
                largestAt, largest);

    std::ostringstream out;
    out << "// The 3D mean face of core/mpeg4/head_pose_3d.hpp. Generated by ftd-mean-face (rigid\n"
           "// factorisation of dlib's 68 landmarks tracked on the clips below) and the landmarks'\n"
           "// turn slide learned on the same views; do not edit by hand:\n"
           "// scripts/make-mean-face.sh makes it again.\n"
        << sources.str() << "// the slide with the perspective of a " << fov
        << "-degree horizontal field of view (--fov)\n"
        << "#include \"core/mpeg4/head_pose_3d.hpp\"\n\nnamespace ftd::mpeg4 {\n\n"
        << "const MeanFace3d kMeanFace3d = {{\n";
    char line[128];
    for (std::size_t i = 0; i < face->size(); ++i) {
        const auto &p = (*face)[i];
        std::snprintf(line, sizeof line, "    {%.2f, %.2f, %.2f},  // %zu\n", p.x, p.y, p.z, i);
        out << line;
    }
    out << "}};\n\n"
        << "// How each landmark slides over the face per unit tan(yaw) (learnTurnSlide).\n"
        << "const TurnSlide kTurnSlide = {{\n";
    for (std::size_t i = 0; i < slide->size(); ++i) {
        const Point &p = (*slide)[i];
        std::snprintf(line, sizeof line, "    {%.2f, %.2f},  // %zu\n", p.x, p.y, i);
        out << line;
    }
    out << "}};\n\n}  // namespace ftd::mpeg4\n";
    if (auto w = drivers::writeFileAtomic(args.get("out"), out.str()); !w) {
        std::cerr << "ftd-mean-face: " << w.error().describe() << "\n";
        return 1;
    }
    return 0;
}

}  // namespace

int main(int argc, char **argv) {
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        std::cerr << "ftd-mean-face: " << e.what() << "\n";
        return 1;
    }
}
