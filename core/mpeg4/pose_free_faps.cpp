#include "core/mpeg4/pose_free_faps.hpp"

#include "core/mpeg4/head_pose.hpp"

namespace ftd::mpeg4 {

Result<PoseRemoval> parsePoseRemoval(const std::string &name) {
    if (name == "3d") return PoseRemoval::MeanFace3dSlide;
    if (name == "3d-rigid") return PoseRemoval::MeanFace3d;
    if (name == "2d") return PoseRemoval::Similarity2d;
    return makeError(ErrorCode::InvalidArgument, "expected 3d, 3d-rigid or 2d, got '" + name + "'");
}

Result<PoseFreeFapMeasure> PoseFreeFapMeasure::create(const FeaturePoints &neutral,
                                                      const IbugLandmarks *neutralLandmarks,
                                                      PoseRemoval removal, double focalPx) {
    PoseFreeFapMeasure m;
    m.removal_ = removal;
    m.focalPx_ = focalPx;
    m.neutral_ = neutral;
    auto fapus = measureFapus(neutral);
    if (!fapus) return fapus.error();
    m.fapus_ = *fapus;
    if (neutralLandmarks) {
        if (auto p = fitHeadPose3d(*neutralLandmarks); p) m.neutralPose_ = *p;
    }
    if (m.neutralPose_ && removal != PoseRemoval::Similarity2d) {
        const TurnSlide *slide = removal == PoseRemoval::MeanFace3dSlide ? &kTurnSlide : nullptr;
        if (auto fr = frontalFeaturePoints(neutral, *m.neutralPose_, kMeanFace3d, slide, focalPx);
            fr) {
            if (auto fu = measureFapus(*fr); fu) {
                m.frontalNeutral_ = *fr;
                m.frontalFapus_ = *fu;
            }
        }
    }
    return m;
}

Result<PoseFreeFaps> PoseFreeFapMeasure::measure(const FeaturePoints &frame,
                                                 const IbugLandmarks *landmarks) const {
    PoseFreeFaps out;
    if (landmarks) {
        if (auto p = fitHeadPose3d(*landmarks); p) out.pose = *p;
    }
    std::optional<FeaturePoints> frontal;
    if (frontalNeutral_ && out.pose) {
        const TurnSlide *slide = removal_ == PoseRemoval::MeanFace3dSlide ? &kTurnSlide : nullptr;
        if (auto fr = frontalFeaturePoints(frame, *out.pose, kMeanFace3d, slide, focalPx_); fr)
            frontal = *fr;
    }
    out.frontal = frontal.has_value();
    const FeaturePoints &ref = frontal ? *frontalNeutral_ : neutral_;
    auto posed = removePose(frontal ? *frontal : frame, ref);
    if (!posed) return posed.error();
    out.faps = extractFaps(posed->points, ref, frontal ? frontalFapus_ : fapus_);
    out.headRollFap = posed->headRollFap;
    return out;
}

}  // namespace ftd::mpeg4
