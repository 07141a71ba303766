#include "tools/common/performer_clip.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/mpeg4/fapu.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/mpeg4/head_pose.hpp"
#include "drivers/camera/clock.hpp"
#include "drivers/files/file_io.hpp"
#include "drivers/replay/replay_source.hpp"
#include "common/cli/cli.hpp"

namespace ftd::tools {

using mpeg4::FeaturePoints;

Result<face::FaceLandmarker> openLandmarker(const std::string &path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return makeError(ErrorCode::NotFound,
                         path + ": cannot open dlib's landmark model (install libdlib-data, or "
                                "pass --landmarks PATH)");
    }
    return face::FaceLandmarker::create(in, path);
}

namespace {

Result<std::vector<std::pair<int, FeaturePoints>>> readCsv(const std::string &path, const std::string &text) {
    std::istringstream in(text);
    std::string line;
    int lineNo = 0;
    std::vector<int> colFp, colAxis;  // per column: product FP index and 0 = x, 1 = y
    auto bad = [&](const std::string &why) {
        return makeError(ErrorCode::ParseError, path + ":" + std::to_string(lineNo) + ": " + why);
    };
    std::vector<std::pair<int, FeaturePoints>> out;
    while (std::getline(in, line)) {
        ++lineNo;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty() || line[0] == '#') continue;
        std::vector<std::string> cells;
        std::stringstream ls(line);
        std::string c;
        while (std::getline(ls, c, ',')) cells.push_back(c);
        if (colFp.empty()) {
            if (cells.empty() || cells[0] != "frame") return bad("header must start with 'frame'");
            std::vector<int> seen(mpeg4::kFpCount * 2, 0);
            for (std::size_t i = 1; i < cells.size(); ++i) {
                const std::string &h = cells[i];
                const auto dot = h.rfind('.');
                const auto id = dot == std::string::npos ? std::nullopt : mpeg4::parseFeaturePointId(h.substr(0, dot));
                const std::size_t idx = id ? mpeg4::productIndex(*id).value_or(mpeg4::kFpCount) : mpeg4::kFpCount;
                const std::string axis = dot == std::string::npos ? "" : h.substr(dot + 1);
                if (idx == mpeg4::kFpCount || (axis != "x" && axis != "y")) return bad("column '" + h + "' is not FP.x or FP.y of the 32 FPs");
                colFp.push_back(static_cast<int>(idx));
                colAxis.push_back(axis == "y");
                seen[idx * 2 + (axis == "y")]++;
            }
            for (std::size_t i = 0; i < seen.size(); ++i) {
                if (seen[i] != 1) return bad("column " + mpeg4::kProductFps[i / 2].toString() + (i % 2 ? ".y" : ".x") + " missing or repeated");
            }
            continue;
        }
        if (cells.size() != colFp.size() + 1) return bad("expected " + std::to_string(colFp.size() + 1) + " values, found " + std::to_string(cells.size()));
        FeaturePoints f;
        int frame = 0;
        try {
            std::size_t used = 0;
            frame = std::stoi(cells[0], &used);
            if (used != cells[0].size() || frame < 0) throw std::invalid_argument("frame");
            for (std::size_t i = 0; i < colFp.size(); ++i) {
                const double v = std::stod(cells[i + 1], &used);
                if (used != cells[i + 1].size() || !std::isfinite(v)) throw std::invalid_argument("v");
                (colAxis[i] ? f[static_cast<std::size_t>(colFp[i])].y : f[static_cast<std::size_t>(colFp[i])].x) = v;
            }
        } catch (const std::exception &) {
            return bad("a value is not a number");
        }
        out.emplace_back(frame, f);
    }
    if (colFp.empty()) return bad("no header line");
    return out;
}

Result<std::vector<std::pair<int, FeaturePoints>>> readJson(const std::string &path, const std::string &text) {
    std::vector<std::pair<int, FeaturePoints>> out;
    try {
        const auto j = nlohmann::json::parse(text);
        const auto &frames = j.at("frames");
        for (std::size_t k = 0; k < frames.size(); ++k) {
            const auto &fr = frames[k];
            const int frame = fr.at("frame").get<int>();
            if (frame < 0) throw std::invalid_argument("frames[" + std::to_string(k) + "].frame is negative");
            FeaturePoints f;
            const auto &pts = fr.at("points");
            for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) {
                const std::string id = mpeg4::kProductFps[i].toString();
                if (!pts.contains(id)) throw std::invalid_argument("frames[" + std::to_string(k) + "].points lacks " + id);
                const auto &xy = pts.at(id);
                if (!xy.is_array() || xy.size() != 2) throw std::invalid_argument("frames[" + std::to_string(k) + "].points." + id + " must be [x, y]");
                f[i] = {xy[0].get<double>(), xy[1].get<double>()};
            }
            out.emplace_back(frame, f);
        }
    } catch (const std::exception &e) {
        return makeError(ErrorCode::ParseError, path + ": " + e.what());
    }
    return out;
}

// A shape with pose removed onto a reference, as a vector, for comparing expressions.
Eigen::VectorXd posedShape(const FeaturePoints &f, const FeaturePoints &ref) {
    Eigen::VectorXd v(2 * mpeg4::kFpCount);
    auto s = mpeg4::fitPose(f, ref);
    const FeaturePoints p = s ? s->apply(f) : f;
    for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) {
        v[2 * i] = p[i].x;
        v[2 * i + 1] = p[i].y;
    }
    return v;
}

double median(std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

struct NeutralCheck {
    double mouthWidth = 0, mouthOpen = 0;  // per eye distance
};
NeutralCheck measure(const FeaturePoints &f) {
    const double es = distance(f.at(3, 5), f.at(3, 6));
    return {distance(f.at(8, 3), f.at(8, 4)) / es, distance(f.at(2, 2), f.at(2, 3)) / es};
}

}  // namespace

Result<std::vector<std::pair<int, FeaturePoints>>> readAnnotations(const std::string &path) {
    auto text = drivers::readFile(path, 256u << 20);
    if (!text) return text.error();
    const auto first = text->find_first_not_of(" \t\r\n");
    if (first != std::string::npos && (*text)[first] == '{') return readJson(path, *text);
    return readCsv(path, *text);
}

Result<PerformerClip> loadPerformerClip(const std::string &path, const ClipOptions &o,
                                        face::FaceLandmarker *landmarker) {
    // The clip plays through the fake camera, as fast as it decodes: the same code path as the
    // device. A folder of images or a single image works too.
    drivers::ReplaySource source(drivers::ReplayOptions{path}, std::make_shared<drivers::SteadyClock>());
    auto format = source.configure(drivers::SourceConfig{});
    if (!format) return format.error();  // the replay source names the path
    if (auto started = source.start(); !started) return started.error();
    PerformerClip clip;
    clip.path = path;
    clip.fps = source.clipFps();
    if (!(clip.fps > 0 && clip.fps < 1000)) clip.fps = 25;

    std::map<int, FeaturePoints> given;
    if (!o.annotations.empty()) {
        auto a = readAnnotations(o.annotations);
        if (!a) return a.error();
        for (auto &[k, f] : *a) given[k] = f;
    }
    // Decode everything once (clips are small), keeping every stride-th frame.
    std::vector<std::pair<int, cv::Mat>> decoded;
    for (int read = 0; o.firstFrames <= 0 || read < o.firstFrames; ++read) {
        auto frame = source.nextFrame(std::chrono::seconds(5));
        if (!frame) {
            if (source.endOfStream()) break;
            return makeError(frame.error().code, path + ": " + frame.error().message);
        }
        const int k = static_cast<int>(frame->sequence());
        const bool wanted = k % std::max(1, o.stride) == 0 || (o.neutralFrame && k == *o.neutralFrame);
        if (!wanted) continue;
        auto bgr = frame->bgr();
        if (!bgr) return makeError(bgr.error().code, path + ": frame " + std::to_string(k) + ": " + bgr.error().message);
        decoded.emplace_back(k, *bgr);
    }
    source.stop();
    clip.decoded = static_cast<int>(decoded.size());
    if (!decoded.empty()) clip.lastDecoded = decoded.back().first;
    if (decoded.empty()) return makeError(ErrorCode::ParseError, path + ": no frames could be decoded");
    if (o.neutralFrame && std::none_of(decoded.begin(), decoded.end(), [&](auto &d) { return d.first == *o.neutralFrame; })) {
        return makeError(ErrorCode::InvalidArgument, "--neutral-frame " + std::to_string(*o.neutralFrame) + ": " + path + " has only " + std::to_string(decoded.size() * std::max(1, o.stride)) + " frames");
    }
    // With time selection, thin out before the costly landmark step.
    std::vector<std::size_t> order(decoded.size());
    std::iota(order.begin(), order.end(), 0);
    const bool byTime = o.select != "fap";
    if (byTime && static_cast<int>(order.size()) > o.maxFrames) {
        std::vector<std::size_t> keep;
        for (int i = 0; i < o.maxFrames; ++i) keep.push_back(static_cast<std::size_t>(i) * order.size() / static_cast<std::size_t>(o.maxFrames));
        order = keep;
    }
    cli::Progress bar("landmarks", static_cast<long>(order.size()));
    std::vector<texture::TrainingFrame> frames;
    auto findFps = [&](int k, const cv::Mat &image) -> std::optional<FeaturePoints> {
        if (!given.empty()) {
            const auto it = given.find(k);
            if (it == given.end()) return std::nullopt;
            return it->second;
        }
        const auto faces = landmarker->detect(image, {o.detectScale});
        if (faces.empty()) return std::nullopt;
        const mpeg4::IbugLandmarks l = landmarker->fit(image, faces[0].rect);
        clip.landmarks[k] = l;
        return mpeg4::fromIbug68(l);
    };
    bool neutralSeen = false;
    for (std::size_t n = 0; n < order.size(); ++n) {
        auto &[k, image] = decoded[order[n]];
        auto fps = findFps(k, image);
        if (o.progress) bar.update(static_cast<long>(n + 1));
        if (!fps) {
            ++clip.noFace;
            continue;
        }
        if (o.neutralFrame && k == *o.neutralFrame) neutralSeen = true;
        frames.push_back({image, *fps, k});
    }
    if (o.neutralFrame && !neutralSeen) {
        // The requested neutral may have been thinned out: add it.
        for (auto &[k, image] : decoded) {
            if (k != *o.neutralFrame) continue;
            auto fps = findFps(k, image);
            if (!fps) return makeError(ErrorCode::NotFound, path + ": no face in --neutral-frame " + std::to_string(k));
            frames.push_back({image, *fps, k});
            std::sort(frames.begin(), frames.end(), [](auto &a, auto &b) { return a.index < b.index; });
        }
    }
    if (o.progress) bar.finish();
    decoded.clear();
    if (frames.size() < 10) {
        return makeError(ErrorCode::NotFound, path + ": a face was found in only " + std::to_string(frames.size()) + " of " + std::to_string(order.size()) + " frames (10 needed)");
    }

    // FAP-space selection: farthest-point sampling over pose-free shapes.
    const FeaturePoints ref = frames.front().fps;
    std::vector<Eigen::VectorXd> shapes;
    for (const auto &f : frames) shapes.push_back(posedShape(f.fps, ref));
    if (!byTime && static_cast<int>(frames.size()) > o.maxFrames) {
        std::vector<double> dist(frames.size(), 1e300);
        std::vector<char> taken(frames.size(), 0);
        std::size_t cur = 0;
        for (int s = 0; s < o.maxFrames; ++s) {
            taken[cur] = 1;
            std::size_t next = 0;
            double best = -1;
            for (std::size_t i = 0; i < frames.size(); ++i) {
                dist[i] = std::min(dist[i], (shapes[i] - shapes[cur]).squaredNorm());
                if (!taken[i] && dist[i] > best) best = dist[i], next = i;
            }
            cur = next;
        }
        std::vector<texture::TrainingFrame> kept;
        std::vector<Eigen::VectorXd> keptShapes;
        for (std::size_t i = 0; i < frames.size(); ++i) {
            if (taken[i] || (o.neutralFrame && frames[i].index == *o.neutralFrame)) {
                kept.push_back(frames[i]);
                keptShapes.push_back(shapes[i]);
            }
        }
        frames.swap(kept);
        shapes.swap(keptShapes);
    }

    // The neutral: the one asked for, else frame 0 when it looks neutral, else the frame
    // closest to the clip's median shape (most frames of a performance are near rest).
    std::vector<double> widths, opens;
    for (const auto &f : frames) {
        const auto m = measure(f.fps);
        widths.push_back(m.mouthWidth);
        opens.push_back(m.mouthOpen);
    }
    const double medWidth = median(widths), medOpen = median(opens);
    auto problems = [&](const FeaturePoints &f) {
        const auto m = measure(f);
        std::string p;
        // Wider than the clip usually is, and wider than a resting mouth usually is (about 0.8
        // of the pupil distance): the relative test alone flags a wide-mouthed performer whose
        // clip is mostly puckers and yawns (d18), the absolute one a wide face at rest.
        if (m.mouthWidth > 1.06 * medWidth && m.mouthWidth > 0.92) {
            std::ostringstream os;
            os.precision(2);
            os << "mouth width " << m.mouthWidth << " of the eye distance against a clip median of " << medWidth << " (smiling?)";
            p = os.str();
        }
        if (m.mouthOpen > medOpen + 0.08) {
            std::ostringstream os;
            os.precision(2);
            os << (p.empty() ? "" : "; ") << "mouth open " << m.mouthOpen << " of the eye distance (median " << medOpen << ")";
            p += os.str();
        }
        return p;
    };
    std::size_t neutralRow = 0;
    if (o.neutralFrame) {
        for (std::size_t i = 0; i < frames.size(); ++i) {
            if (frames[i].index == *o.neutralFrame) neutralRow = i;
        }
        const std::string p = problems(frames[neutralRow].fps);
        if (!p.empty()) clip.warnings.push_back("neutral frame " + std::to_string(*o.neutralFrame) + " does not look neutral: " + p);
    } else {
        const std::string p = problems(frames[0].fps);
        if (!p.empty()) {
            Eigen::VectorXd med(shapes[0].size());
            for (Eigen::Index d = 0; d < med.size(); ++d) {
                std::vector<double> col;
                for (const auto &s : shapes) col.push_back(s[d]);
                med[d] = median(col);
            }
            double best = 1e300;
            for (std::size_t i = 0; i < frames.size(); ++i) {
                const double dd = (shapes[i] - med).squaredNorm();
                if (dd < best && problems(frames[i].fps).empty()) best = dd, neutralRow = i;
            }
            clip.warnings.push_back("frame " + std::to_string(frames[0].index) + " does not look neutral (" + p + "); using frame " + std::to_string(frames[neutralRow].index) + ", the closest to the clip's median shape (override with --neutral-frame)");
        }
    }
    if (!mpeg4::measureFapus(frames[neutralRow].fps)) {
        return makeError(ErrorCode::Degenerate, path + ": neutral frame " + std::to_string(frames[neutralRow].index) + ": " + mpeg4::measureFapus(frames[neutralRow].fps).error().message);
    }
    clip.neutral = frames[neutralRow];
    clip.frames = std::move(frames);
    return clip;
}

}  // namespace ftd::tools
