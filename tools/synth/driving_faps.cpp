#include "tools/synth/driving_faps.hpp"

#include <algorithm>
#include <fstream>

#include "core/mpeg4/fap_ease.hpp"
#include "core/mpeg4/fap_file.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/mpeg4/head_pose_3d.hpp"
#include "core/mpeg4/pose_free_faps.hpp"
#include "tools/common/performer_clip.hpp"

namespace ftd::tools {

Result<DrivingFaps> fapsFromFile(const std::string &path, int firstFrames,
                                 const mpeg4::Fapus &target) {
    DrivingFaps d;
    std::ifstream in(path);
    if (!in) return makeError(ErrorCode::NotFound, path + ": cannot open");
    auto seq = mpeg4::readFap(in, path);
    if (!seq) return seq.error();
    if (seq->frames.empty()) return makeError(ErrorCode::InvalidArgument, path + ": no frames");
    d.fps = seq->fps;
    for (const auto &f : seq->frames) {
        if (firstFrames > 0 && static_cast<int>(d.faps.size()) >= firstFrames) break;
        d.faps.push_back(mpeg4::toFapVector(f));
        // FAPs 48-50 (head pitch, yaw, roll) at 47-49.
        d.heads.push_back(synth::HeadPose::fromFaps(f.mask[47] ? f.values[47] : 0.0,
                                                    f.mask[48] ? f.values[48] : 0.0,
                                                    f.mask[49] ? f.values[49] : 0.0));
        d.frameOf.push_back(-1);
        d.faceFound.push_back(false);
    }
    double best = 1e300;
    for (std::size_t i = 0; i < d.faps.size(); ++i) {
        const double e = synth::expressionEnergy(d.faps[i], target);
        if (e < best) best = e, d.neutralRow = static_cast<int>(i);
    }
    return d;
}

Result<DrivingFaps> fapsFromVideo(const std::string &path, const SynthSettings &s,
                                  face::FaceLandmarker &landmarker) {
    DrivingFaps d;
    tools::ClipOptions co;
    co.maxFrames = 100'000'000;
    co.stride = s.stride;
    co.firstFrames = s.firstFrames;
    co.neutralFrame = s.neutralFrame;
    auto clip = tools::loadPerformerClip(path, co, &landmarker);
    if (!clip) return clip.error();
    for (const auto &w : clip->warnings) d.warnings.push_back(w);
    d.fps = clip->fps / s.stride;
    auto fapus = mpeg4::measureFapus(clip->neutral.fps);
    if (!fapus)
        return makeError(fapus.error().code,
                         path + ": the neutral frame: " + fapus.error().message);
    d.performerFapus = *fapus;
    d.performerNeutral = synth::PerformerFrame{clip->neutral.image, clip->neutral.fps};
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
        clip->neutral.fps, landmarksOf(clip->neutral.index), s.poseRemoval,
        mpeg4::focalLengthPx(clip->neutral.image.cols, s.fovDegrees));
    if (!measure)
        return makeError(measure.error().code,
                         path + ": the neutral frame: " + measure.error().message);
    const auto &neutralPose = measure->neutralPose();
    int heldFrame = -1;
    mpeg4::FapEaser easer(0.5);
    bool easing = false;
    double easeStart = 0;
    for (int k = clip->frames.front().index; k <= last; k += s.stride) {
        bool found = false;
        while (next < clip->frames.size() && clip->frames[next].index < k) ++next;
        if (next < clip->frames.size() && clip->frames[next].index == k) {
            const auto &f = clip->frames[next];
            if (auto m = measure->measure(f.fps, landmarksOf(f.index)); m) {
                d.poseFallbacks += s.poseRemoval != mpeg4::PoseRemoval::Similarity2d && !m->frontal;
                held = m->faps;
                heldHead = synth::HeadPose::fromHeadRollFap(m->headRollFap);
                if (neutralPose && m->pose) {
                    heldHead = {m->pose->roll - neutralPose->roll, m->pose->yaw - neutralPose->yaw,
                                m->pose->pitch - neutralPose->pitch};
                }
                d.performer.push_back({f.image, f.fps, d.performerFapus});
                heldFrame = static_cast<int>(d.performer.size()) - 1;
                found = true;
            }
            if (f.index == clip->neutral.index) d.neutralRow = static_cast<int>(d.faps.size());
        }
        if (heldFrame < 0) continue;
        const double t = k / clip->fps;
        if (!found && !easing) easer.start(held, t), easeStart = t;
        easing = !found;
        d.faps.push_back(easing ? easer.at(t) : held);
        // The head comes to the front and upright over the same half second.
        const double share = easing ? std::max(0.0, 1.0 - (t - easeStart) / 0.5) : 1.0;
        d.heads.push_back({share * heldHead.roll, share * heldHead.yaw, share * heldHead.pitch});
        d.frameOf.push_back(heldFrame);
        d.faceFound.push_back(found);
    }
    if (d.faps.empty())
        return makeError(ErrorCode::NotFound, path + ": no frame with a usable face");
    return d;
}

}  // namespace ftd::tools
