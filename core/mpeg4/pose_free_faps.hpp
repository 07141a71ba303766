#pragma once
// The FAPs of a performer's frame against their neutral with the head's pose taken out, as
// `ftd-synth --drive` measures them on every frame of a clip: either the 2D similarity to the
// neutral (head_pose.hpp: roll only, so yaw and pitch leak into the FAPs as lip and brow
// movements), or both faces taken to a frontal view by the 3D mean face first (head_pose_3d.hpp,
// optionally with the landmarks' turn slide), then the 2D similarity for what is left. The live
// tracker does the same steps around its own calibrated, blended neutral
// (core/track/face_tracker.cpp). Values only: immutable after create(), thread-safe to share.

#include <optional>
#include <string>

#include "core/common/result.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/mpeg4/fapu.hpp"
#include "core/mpeg4/feature_points.hpp"
#include "core/mpeg4/head_pose_3d.hpp"
#include "core/mpeg4/ibug68.hpp"

namespace ftd::mpeg4 {

enum class PoseRemoval {
    MeanFace3dSlide,  // "3d": frontal FPs by the 3D mean face, less the turn slide (kTurnSlide)
    MeanFace3d,       // "3d-rigid": frontal FPs by the 3D mean face alone
    Similarity2d,     // "2d": the FPs as seen, the 2D similarity only
};
// "3d", "3d-rigid" or "2d"; anything else fails (InvalidArgument) naming the value.
Result<PoseRemoval> parsePoseRemoval(const std::string &name);

struct PoseFreeFaps {
    FapVector faps{};
    double headRollFap = 0.0;  // the 2D similarity's roll (FAP 50, AU); ~0 on frontal FPs
    bool frontal = false;      // the 3D removal applied (false: this frame fell back to 2D)
    // The frame's 3D head pose when landmarks were given and the fit succeeded, whatever the
    // removal (the avatar's head motion uses it).
    std::optional<HeadPose3d> pose;
};

class PoseFreeFapMeasure {
public:
    // The neutral's FPs and, for the 3D removals, its 68 landmarks (null: annotations, no
    // landmarks; then every frame is measured in 2D), and the camera's focal length in pixels
    // for the 3D removals' perspective correction (frontalFeaturePoints; 0: none). Fails when
    // the neutral's FAPUs cannot be measured (coincident FPs). When the neutral's 3D pose or
    // frontal FPs cannot be had, the measure falls back to 2D for every frame.
    static Result<PoseFreeFapMeasure> create(const FeaturePoints &neutral,
                                             const IbugLandmarks *neutralLandmarks,
                                             PoseRemoval removal, double focalPx = 0.0);

    // The FAPs of one frame (its FPs and, when known, its landmarks). A 3D removal applies when
    // both the neutral and this frame have a frontal view; otherwise the frame is measured in 2D
    // against the neutral as seen. Fails (Degenerate) when the 2D similarity cannot be fitted.
    Result<PoseFreeFaps> measure(const FeaturePoints &frame, const IbugLandmarks *landmarks) const;

    // The neutral's 3D pose (null without landmarks or when the fit failed).
    const std::optional<HeadPose3d> &neutralPose() const { return neutralPose_; }
    bool threeD() const { return frontalNeutral_.has_value(); }

private:
    PoseRemoval removal_ = PoseRemoval::Similarity2d;
    double focalPx_ = 0.0;
    FeaturePoints neutral_;
    Fapus fapus_{};
    std::optional<HeadPose3d> neutralPose_;
    std::optional<FeaturePoints> frontalNeutral_;
    Fapus frontalFapus_{};
};

}  // namespace ftd::mpeg4
