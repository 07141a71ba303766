// ftd-track: the live tracker on a clip, frame by frame: the FAP stream (.fap, with head pitch,
// yaw and roll as FAPs 48-50; with --pose 2d roll only), optionally every frame's tracker state
// as JSON, an overlay video of the 32 FPs and the tracker state, and a PNG contact sheet of it.
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/face/face_landmarker.hpp"
#include "core/mpeg4/fap_file.hpp"
#include "core/track/face_tracker.hpp"
#include "drivers/camera/open_source.hpp"
#include "drivers/camera/source_uri.hpp"
#include "drivers/files/file_io.hpp"
#include "common/cli/cli.hpp"
#include "tools/common/track_draw.hpp"

using namespace ftd;

namespace {

// Frames come from any source URI of the drivers (replay:PATH, v4l2:..., libcamera:..., auto),
// through the same FrameSource as on the device; a plain path means replay:PATH. A clip is
// read as fast as it decodes unless the URI asks for realtime=1.
struct Clip {
    std::unique_ptr<drivers::FrameSource> source;
    double fps = 25.0;
    long frames = -1;  // -1 when unknown (a live camera)
    std::string path;  // what names the stream in the outputs
};

Result<Clip> openClip(drivers::SourceEnvironment &env, const std::string &given) {
    const std::string uri = given.find(':') == std::string::npos || given.rfind("/", 0) == 0
                                ? "replay:" + given
                                : given;
    auto parsed = drivers::parseSourceUri(uri);
    if (!parsed) return parsed.error();
    auto source = drivers::openSource(uri, env);
    if (!source) return source.error();
    // openSource configured it; configuring again (same settings) tells the rate.
    auto format = (*source)->configure(parsed->config);
    if (!format) return format.error();
    if (auto started = (*source)->start(); !started) return started.error();
    Clip clip;
    clip.path = parsed->kind == drivers::SourceKind::Replay ? parsed->target : uri;
    if (format->fps > 0.0 && format->fps <= mpeg4::kMaxFapFps) clip.fps = format->fps;
    if (parsed->kind == drivers::SourceKind::Replay) {
        // The frame count only sizes the progress bar and the contact sheet's spacing.
        cv::VideoCapture probe(parsed->target);
        const double n = probe.isOpened() ? probe.get(cv::CAP_PROP_FRAME_COUNT) : 0;
        if (std::isfinite(n) && n > 0) clip.frames = static_cast<long>(n);
    }
    clip.source = std::move(*source);
    return clip;
}

std::string stem(const std::string &path) {
    std::string s = path.substr(path.find_last_of('/') + 1);
    if (const auto dot = s.find_last_of('.'); dot != std::string::npos && dot > 0) s.resize(dot);
    for (char &c : s) {
        if (std::isspace(static_cast<unsigned char>(c))) c = '_';
    }
    return s.empty() ? "ftd" : s;
}

nlohmann::json toJson(const track::TrackResult &r, long n) {
    nlohmann::json j;
    j["frame"] = n;
    j["t"] = r.timestamp;
    j["state"] = track::toString(r.state);
    j["calibration"] = track::toString(r.calibration);
    j["visitor"] = r.visitor;
    if (r.acquired) j["acquired"] = true;
    if (r.newVisitor) j["newVisitor"] = true;
    if (r.reseeded) j["reseeded"] = true;
    if (std::isfinite(r.identityDistance)) j["identityDistance"] = r.identityDistance;
    if (std::isfinite(r.appearanceDistance)) j["appearanceDistance"] = r.appearanceDistance;
    if (r.searched) j["facesSeen"] = r.facesSeen;
    if (r.hasFace() || r.state == track::TrackState::Lost) {
        j["box"] = {r.box.x, r.box.y, r.box.width, r.box.height};
        nlohmann::json pts = nlohmann::json::array();
        for (const Point &p : r.fps.points()) pts.push_back({p.x, p.y});
        j["fps"] = pts;
        nlohmann::json marks = nlohmann::json::array();
        for (const Point &p : r.landmarks) marks.push_back({p.x, p.y});
        j["landmarks"] = marks;
        nlohmann::json q;
        q["shapeResidual"] = r.quality.shapeResidual;
        q["nonRigidChange"] = r.quality.nonRigidChange;
        q["jump"] = r.quality.jump;
        if (r.quality.checked) {
            q["detectorScore"] = std::isfinite(r.quality.detectorScore)
                                     ? nlohmann::json(r.quality.detectorScore)
                                     : nlohmann::json(nullptr);
        }
        q["poor"] = r.quality.poor;
        q["poorRun"] = r.quality.poorRun;
        j["quality"] = q;
    }
    if (r.hasFaps) {
        j["faps"] = r.faps;
        j["rawFaps"] = r.rawFaps;
        j["headRoll"] = r.headRoll;
        j["rawHeadRoll"] = r.rawHeadRoll;
        if (r.hasHeadPitchYaw) {
            j["headPitch"] = r.headPitch;
            j["headYaw"] = r.headYaw;
            j["rawHeadPitch"] = r.rawHeadPitch;
            j["rawHeadYaw"] = r.rawHeadYaw;
        }
        if (r.clampedFaps > 0) j["clampedFaps"] = r.clampedFaps;
    }
    return j;
}

int run(int argc, char **argv) {
    cli::Parser args(
        "ftd-track", "--source URI --out-fap F.fap [options]",
        "Runs the live face tracker on a clip, frame by frame, and writes the FAP stream of the "
        "visitor\n(31 FAPs plus head pitch, yaw and roll as FAPs 48-50; a frame without FAPs - no face, a poor fit, "
        "a visitor\nnot yet calibrated - is written with an empty mask).");
    args.option("source", "URI", "a clip path, or any source URI (replay:PATH?realtime=1, v4l2:/dev/video0, libcamera:0, auto)");
    args.option("out-fap", "F.fap", "the FAP stream");
    args.option("out-json", "F.json", "every frame's tracker state, 68 landmarks, FPs and FAPs");
    args.option("overlay", "OUT.mp4", "a video of the frames with the 32 FPs and the tracker state");
    args.option("contact-sheet", "OUT.png", "a PNG of every Nth overlay frame (see --sheet-every)");
    args.option("sheet-every", "N", "frames between contact-sheet tiles (default: about 80 tiles)");
    args.option("sheet-from", "N", "first frame of the contact sheet", "0");
    args.option("sheet-to", "N", "last frame of the contact sheet (default: the end)");
    args.option("model", "PATH", "dlib's 68-point shape predictor", FTD_DLIB_LANDMARKS);
    args.option("max-frames", "N", "stop after N frames");
    args.option("frame-timeout-ms", "MS", "fail when the source delivers no frame for this long", "5000");
    args.option("pick", "largest|central", "which face to take when several are found", "largest");
    args.option("verify-every", "N", "frames between detector re-checks of the tracked box", "5");
    args.option("lost-after", "K", "poor frames in a row after which the face is lost", "5");
    args.option("search-width", "PX", "width the frame is scaled down to for detection", "320");
    args.flag("no-smoothing", "write raw FAPs (no One Euro filter)");
    args.option("pose", "3d|3d-rigid|2d",
                "head pose removal: the 3D mean face with the landmarks' turn slide, the 3D mean face "
                "alone, or the 2D similarity (roll only)", "3d");
    args.option("fov", "DEG",
                "with a 3D --pose: the camera's horizontal field of view, for the perspective "
                "correction of a turning head (0: none)",
                cli::formatDefault(mpeg4::kDefaultHorizontalFovDegrees));
    int code = 0;
    if (!args.parse(argc, argv, code)) return code;
    if (!args.has("source") || !args.has("out-fap")) {
        std::cerr << "ftd-track: --source and --out-fap are required (see ftd-track --help)\n";
        return 2;
    }

    track::TrackerConfig config;
    const std::string pick = args.get("pick");
    if (pick == "largest") {
        config.search.pick = track::FacePick::Largest;
    } else if (pick == "central") {
        config.search.pick = track::FacePick::MostCentral;
    } else {
        std::cerr << "ftd-track: --pick: expected largest or central, got '" << pick << "'\n";
        return 2;
    }
    const std::string pose = args.get("pose");
    if (pose == "3d") {
        config.pose.model = track::PoseModel::MeanFace3d;
    } else if (pose == "3d-rigid") {
        config.pose.model = track::PoseModel::MeanFace3d;
        config.pose.turnSlide = false;
    } else if (pose == "2d") {
        config.pose.model = track::PoseModel::Similarity2d;
    } else {
        std::cerr << "ftd-track: --pose: expected 3d, 3d-rigid or 2d, got '" << pose << "'\n";
        return 2;
    }
    long maxFrames = -1, frameTimeoutMs = 5000;
    bool stalled = false;  // the source went silent: what came before is written, exit 1
    long sheetEvery = 0, sheetFrom = 0, sheetTo = -1;
    try {
        config.tracking.verifyEvery = static_cast<int>(args.getInt("verify-every", 1, 1000));
        config.quality.lostAfter = static_cast<int>(args.getInt("lost-after", 1, 1000));
        config.search.searchWidth = args.getDouble("search-width", 80, 10000);
        config.pose.horizontalFovDegrees =
            args.getDouble("fov", 0, mpeg4::kMaxHorizontalFovDegrees);
        if (args.has("max-frames")) maxFrames = args.getInt("max-frames", 1, 100'000'000);
        frameTimeoutMs = args.getInt("frame-timeout-ms", 10, 600'000);
        if (args.has("sheet-every")) sheetEvery = args.getInt("sheet-every", 1, 100'000'000);
        sheetFrom = args.getInt("sheet-from", 0, 100'000'000);
        if (args.has("sheet-to")) sheetTo = args.getInt("sheet-to", 0, 100'000'000);
    } catch (const std::exception &e) {
        std::cerr << "ftd-track: " << e.what() << "\n";
        return 2;
    }
    config.smoothing.enabled = !args.isSet("no-smoothing");

    drivers::SourceEnvironment env;
    auto clip = openClip(env, args.get("source"));
    if (!clip) {
        std::cerr << "ftd-track: " << clip.error().message << "\n";
        return 1;
    }
    const std::string modelPath = args.get("model");
    std::ifstream model(modelPath, std::ios::binary);
    if (!model) {
        std::cerr << "ftd-track: --model: cannot read '" << modelPath << "'\n";
        return 1;
    }
    auto landmarker = face::FaceLandmarker::create(model, modelPath);
    if (!landmarker) {
        std::cerr << "ftd-track: " << landmarker.error().message << "\n";
        return 1;
    }
    track::FaceTracker tracker(*landmarker, config);

    cv::VideoWriter overlay;
    const bool wantSheet = args.has("contact-sheet");
    const bool wantOverlay = args.has("overlay");
    if (wantSheet && sheetEvery == 0) {
        const long span = (sheetTo >= 0 ? sheetTo + 1 : (clip->frames > 0 ? clip->frames : 4000)) -
                          sheetFrom;
        sheetEvery = std::max(1L, span / 80);
    }
    tools::ContactSheet sheet(10, 200);

    mpeg4::FapSequence seq;
    seq.name = stem(clip->path);
    seq.fps = clip->fps;
    nlohmann::json frames = nlohmann::json::array();
    const bool wantJson = args.has("out-json");

    cli::Progress progress("tracking", clip->frames > 0 ? clip->frames : 0);
    long n = 0, withFace = 0, withFaps = 0, acquisitions = 0, losses = 0, visitors = 0;
    std::vector<long> lostAt, acquiredAt;
    cv::Mat frame;
    double t0 = -1;
    while (maxFrames < 0 || n < maxFrames) {
        auto next = clip->source->nextFrame(std::chrono::milliseconds(frameTimeoutMs));
        if (!next) {
            if (clip->source->endOfStream()) break;
            if (next.error().code == ErrorCode::Timeout) {
                // A source that never delivers (a stalled camera, a hung replay) would otherwise
                // keep the run waiting forever; what was tracked so far is still written.
                std::cerr << "ftd-track: " << clip->path << ": no frame within " << frameTimeoutMs
                          << " ms (--frame-timeout-ms raises the limit); stopping after " << n
                          << " frames\n";
                stalled = true;
                break;
            }
            std::cerr << "ftd-track: " << clip->path << ": " << next.error().message << "\n";
            break;  // unplugged: keep what was tracked so far
        }
        auto bgr = next->bgr();
        if (!bgr) {
            std::cerr << "ftd-track: " << clip->path << ": frame " << n << ": " << bgr.error().message << "\n";
            continue;
        }
        frame = *bgr;
        const double stamp = std::chrono::duration<double>(next->timestamp()).count();
        if (t0 < 0) t0 = stamp;
        const double t = stamp - t0;
        auto r = tracker.process(frame, t);
        if (!r) {
            std::cerr << "ftd-track: " << clip->path << ": frame " << n << ": " << r.error().message
                      << "\n";
            return 1;
        }
        if (r->hasFace()) ++withFace;
        if (r->acquired) {
            ++acquisitions;
            acquiredAt.push_back(n);
        }
        if (r->state == track::TrackState::Lost) {
            ++losses;
            lostAt.push_back(n);
        }
        if (r->newVisitor) ++visitors;
        if (r->hasFaps) {
            ++withFaps;
            seq.frames.push_back(mpeg4::toFapFrame(static_cast<int>(n), r->faps, &r->headRoll,
                                                   r->hasHeadPitchYaw ? &r->headPitch : nullptr,
                                                   r->hasHeadPitchYaw ? &r->headYaw : nullptr));
        } else {
            mpeg4::FapFrame empty;
            empty.number = static_cast<int>(n);
            seq.frames.push_back(empty);
        }
        if (wantJson) frames.push_back(toJson(*r, n));
        const bool sheetFrame = wantSheet && n >= sheetFrom && (sheetTo < 0 || n <= sheetTo) &&
                                (n - sheetFrom) % sheetEvery == 0;
        if (wantOverlay || sheetFrame) {
            cv::Mat drawn = frame.channels() == 3 ? frame.clone() : cv::Mat();
            if (drawn.empty()) {
                cv::cvtColor(frame, drawn,
                             frame.channels() == 4 ? cv::COLOR_BGRA2BGR : cv::COLOR_GRAY2BGR);
            }
            tools::drawTrackOverlay(drawn, *r, n);
            if (wantOverlay) {
                if (!overlay.isOpened()) {
                    const std::string out = args.get("overlay");
                    if (!overlay.open(out, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), clip->fps,
                                      drawn.size())) {
                        std::cerr << "ftd-track: --overlay: cannot write '" << out << "'\n";
                        return 1;
                    }
                }
                overlay.write(drawn);
            }
            if (sheetFrame) sheet.add(drawn);
        }
        ++n;
        progress.update(n);
    }
    progress.finish();
    if (n == 0) {
        std::cerr << "ftd-track: " << clip->path << ": no frames could be read\n";
        return 1;
    }

    std::ostringstream fap;
    fap << "# ftd-track " << clip->path << ": " << n << " frames, " << withFaps
        << " with FAPs (an empty mask where no FAPs)\n";
    mpeg4::writeFap(fap, seq);
    if (auto w = drivers::writeFileAtomic(args.get("out-fap"), fap.str()); !w) {
        std::cerr << "ftd-track: " << w.error().describe() << "\n";
        return 1;
    }
    if (wantJson) {
        nlohmann::json doc;
        doc["source"] = clip->path;
        doc["fps"] = clip->fps;
        doc["frames"] = std::move(frames);
        if (auto w = drivers::writeFileAtomic(args.get("out-json"), doc.dump(1) + "\n"); !w) {
            std::cerr << "ftd-track: " << w.error().describe() << "\n";
            return 1;
        }
    }
    if (wantSheet && !sheet.empty()) {
        const std::string out = args.get("contact-sheet");
        try {
            if (!cv::imwrite(out, sheet.render())) throw std::runtime_error("imwrite failed");
        } catch (const std::exception &e) {
            std::cerr << "ftd-track: --contact-sheet: cannot write '" << out << "' (" << e.what()
                      << ")\n";
            return 1;
        }
    }
    auto list = [](const std::vector<long> &v) {
        std::string s;
        for (long x : v) s += (s.empty() ? "" : " ") + std::to_string(x);
        return s.empty() ? std::string("-") : s;
    };
    std::printf("%s: %ld frames, face in %ld (%.1f%%), FAPs in %ld; %ld acquisitions (frames %s), "
                "%ld losses (frames %s), %ld visitors\n",
                clip->path.c_str(), n, withFace, 100.0 * withFace / n, withFaps, acquisitions,
                list(acquiredAt).c_str(), losses, list(lostAt).c_str(), visitors);
    return stalled ? 1 : 0;
}

}  // namespace

int main(int argc, char **argv) {
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        std::cerr << "ftd-track: " << e.what() << "\n";
        return 1;
    }
}
