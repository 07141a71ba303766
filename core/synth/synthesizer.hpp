#pragma once
// Expression synthesis on a stored target face: the real-time half of the paper (its Section 6)
// and the two baselines it is compared with, on the same code paths.
//
//   Step 1 (once, at create): the target B is warped to the model's neutral shape: Btemp. It is
//     built at the target's scale (the model's shape scaled so its pupils are as far apart as
//     B's) times options.oversample (2 by default, against the blur of resampling twice), so a
//     large portrait keeps its detail; at oversample 1 with a target the size of the model crop
//     this is the paper's Btemp exactly, but for margins beyond the crop where the face comes
//     within 0.6 eye distances of its edge (the demo model's chin is on its last row), so a
//     dropped chin has the portrait's neck to bring down under it.
//   Step 2: FAPs -> SVR bank -> eigenERI coefficients -> R' (conditioned for another face; see
//     ratio_transfer.hpp).
//   Step 3: B' = R' * Btemp, highlights rolled off rather than clipped (hue kept).
//   Step 4: B's new FPs from the FAPs in B's own FAPUs (the jaw and lips of a performer's FAPs
//     by the faces' sizes instead: SynthOptions::mouthByEyeSeparation); B' is warped once, from the
//     model's shape straight into B's face region at the new FPs.
//   Step 5: B' is composited into the full portrait with the feathered face hull, rounded along
//     the jaw (hair, neck and background keep their pixels), and an opened mouth gets its cavity
//     (mouth.hpp).
//
// Method::Geometry is step 4-5 with R' = 1. Method::Liu is the expression ratio mapping of Liu,
// Shan and Zhang (2001): the performer's neutral A and current frame A' and the target B are each
// warped to B's new geometry, R = A'/A is conditioned like R', and B' = R * warped B. It needs
// the performer's frames (setPerformerNeutral, and the current frame per render) and costs three
// image warps (and one of its masks) and a full-resolution ratio per frame where FTD costs one
// warp and a ratio at the ERI's resolution.
//
// Ownership: the model is shared (immutable); the synthesizer owns its target and scratch.
// Thread-safety: not thread-safe (per-frame scratch); use one synthesizer per thread.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "core/ftd/model.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/synth/eyelids.hpp"
#include "core/synth/head_turn.hpp"
#include "core/synth/mouth.hpp"
#include "core/synth/ratio_transfer.hpp"
#include "core/synth/response.hpp"
#include "core/synth/target.hpp"
#include "core/synth/target_warp.hpp"

namespace ftd::synth {

enum class Method { Ftd, Geometry, Liu };
const char *toString(Method method);
Result<Method> parseMethod(const std::string &text);

struct SynthOptions {
    Method method = Method::Ftd;
    TransferOptions transfer;    // how the ratio is conditioned (FTD and Liu)
    bool mouthCavity = true;     // draw the inside of an opened mouth
    bool eyeLids = true;         // draw the lid over a closing eye (eyelids.hpp)
    // Where the texture darkens the portrait (FTD, a luminance ratio), each channel darkens by the
    // portrait's own shading law (skinShading(): its shadows' hue), not all alike: a fold drawn
    // by one factor for the three channels came out blue-grey on the warm lit cheeks of the Mona
    // Lisa and of s4, like a bruise. The luminance's change is the same to first order at the
    // skin's mean colour (over the follow matrix the texture report's grey levels on the
    // expressive fifth went 2.86 -> 2.98). Brightening stays one factor for the three channels
    // (a fold's light is the skin's; a highlight's is the lamp's).
    bool portraitShading = true;
    double featherSigma = 0.05;  // composite feather, in eye distances of the target
    // Btemp resolution over the target's own (0.25..4). At 1 the two resamplings (step 1, then the
    // per-frame warp) blur the face visibly: a zero-FAP round trip of the Mona Lisa gave 33.6 dB
    // PSNR at 1, 41.0 at 2, 46.6 at 3.
    double oversample = 2.0;
    // The largest head roll shown on the avatar, degrees (0: the head never turns). Beyond about
    // 15 degrees the face would leave its region and the neck would shear visibly.
    double maxRollDegrees = 12.0;
    // The largest head yaw and pitch shown (0: never), degrees in the tracker's measure (the 3D
    // mean face's, about half the true angle: head_turn.hpp). Past these a warp of a frontal
    // portrait stretches the near cheek and squeezes the far one visibly; a turn that would fold
    // a triangle is made smaller still (TargetWarp::movedControl).
    double maxYawDegrees = 15.0;
    double maxPitchDegrees = 10.0;
    // Per FAP group, how much more the mesh moves than the FAPs say, so that a landmarker reads
    // the avatar's features moving as far as the performer's (measureResponse, response.hpp);
    // the texture model always sees the FAPs as given. Identity by default.
    ResponseGains response;
    // With the performer's units (PerformerFrame::fapus), the FAPs in MNS (jaw, the lips'
    // heights, the corners' rise) move the mesh by the performer's movement in proportion to the
    // two faces' eye separation, not in the portrait's own mouth-nose separation
    // (mpeg4::mnsByEyeSeparation): over the follow matrix, MNS's ratio between performer and
    // portrait alone put the mouth's opening at 0.58-1.56 of the visitor's for the face's size.
    // FAPs without a performer (a .fap file, a FAP packet) move it in MPEG-4's units as given.
    // Geometry only, as the response: the texture model sees the FAPs as measured.
    bool mouthByEyeSeparation = true;
    // With the performer's units too, the lid FAPs move the mesh by the performer's movement in
    // proportion to the two faces' eye separation where the portrait's eyes are the narrower for
    // their size, each eye's lids never past shut (mpeg4::lidsByEyeSeparation); a portrait with the
    // wider eyes keeps IRISD, so a blink shuts any eye. Geometry only, as above.
    bool lidsByEyeSeparation = true;
    // With the performer's units too, the FAPs in ENS (the brows) move the mesh by the
    // performer's movement in proportion to the two faces' eye separation
    // (mpeg4::ensByEyeSeparation), as the mouth's. Geometry only, as above.
    bool browsByEyeSeparation = true;
};

// A performer's video frame with its FPs (Liu's method; the mouth's interior), and the units
// the FAPs rendered with it were measured in.
struct PerformerFrame {
    cv::Mat image;  // CV_8UC3
    mpeg4::FeaturePoints fps;
    // The performer's FAPUs (their neutral's) when known: with SynthOptions::mouthByEyeSeparation
    // the jaw and the lips then move the portrait in proportion to its size (mnsByEyeSeparation),
    // and with lidsByEyeSeparation the lids of a portrait with narrower eyes.
    std::optional<mpeg4::Fapus> fapus = std::nullopt;
};

// The FAPs as the mesh takes them from a performer measured in `performer`'s units, on a portrait
// in `target`'s: SynthOptions' retargeting by the faces' sizes, each step as on (the mouth's MNS,
// the lids, the brows' ENS). The response gains are not applied here. Pure.
mpeg4::FapVector retargetedBySize(const mpeg4::FapVector &faps, const SynthOptions &options,
                                  const mpeg4::Fapus &performer, const mpeg4::Fapus &target);

class Synthesizer {
public:
    // Step 1. Requires a finalised model (from readModel or the trainer). Fails (InvalidArgument)
    // on options out of range.
    static Result<Synthesizer> create(std::shared_ptr<const texture::FtdModel> model, TargetFace target,
                                      const SynthOptions &options = {});

    // Liu's method: the performer's neutral frame, once, before the first render.
    Result<void> setPerformerNeutral(const PerformerFrame &neutral);

    // Steps 2-5 for one frame. `frame` must be empty (it is then allocated as a copy of the
    // target image) or hold the target image or an earlier frame of this synthesizer: only the
    // target's region is rewritten. Liu requires `current` (the performer frame the FAPs come
    // from) and setPerformerNeutral(); FTD and Geometry take the inside of an opened mouth from it
    // when given (mouth.hpp), and draw one otherwise.
    Result<void> render(const mpeg4::FapVector &faps, cv::Mat &frame, const PerformerFrame *current = nullptr);
    // The same with the head's motion shown (HeadPose, head_turn.hpp): roll, yaw and pitch, each
    // clamped to its SynthOptions bound.
    Result<void> render(const mpeg4::FapVector &faps, cv::Mat &frame, const PerformerFrame *current,
                        const HeadPose &head);
    // Convenience: a new full frame.
    Result<cv::Mat> render(const mpeg4::FapVector &faps, const PerformerFrame *current = nullptr);

    const TargetFace &target() const { return target_; }
    const SynthOptions &options() const { return options_; }
    const texture::FtdModel &model() const { return *model_; }
    // Step 1's result, CV_8UC3: the model's crop at btempScale(), with margins where the face
    // comes near the crop's edge (so a dropped chin has the neck below it to bring down).
    const cv::Mat &btemp() const { return btemp_; }
    double btempScale() const { return scale_; }      // Btemp pixels per model-crop pixel
    // How a darkening ratio deepens each channel (BGR, skinShading() to 1/256; (1, 1, 1) with
    // SynthOptions::portraitShading off).
    cv::Vec3f shading() const { return cv::Vec3f(shade_[0], shade_[1], shade_[2]) / 256.0f; }
    // The ratio applied at the last FTD or Liu frame: CV_32FC1 or C3, at ERI resolution (FTD)
    // or the target region's (Liu).
    const cv::Mat &lastRatio() const { return ratio_; }
    // The part of the frame the renders so far may have written: the bounding rectangle of the
    // target's region and of the boxes the lids and the mouth drew into (empty before the first
    // render). Outside it, every frame this synthesizer rendered into still holds the target
    // image (given empty or holding it): the avatar's JPEG compares only this part with the last
    // picture (firmware/daemon.cpp).
    const cv::Rect &touched() const { return touched_; }
    // The target's control points (image coordinates) at the last frame.
    const std::vector<Point> &lastControl() const { return control_; }
    const TargetWarp &warp() const { return *warp_; }

private:
    Synthesizer() = default;
    void renderFtd(const mpeg4::FapVector &faps);
    Result<void> renderLiu(const PerformerFrame &current);

    std::shared_ptr<const texture::FtdModel> model_;
    TargetFace target_;
    SynthOptions options_;
    double scale_ = 1;
    cv::Mat btemp_, btemp4_;   // Btemp, and with the composite alpha as 4th channel
    cv::Vec3i shade_{256, 256, 256};  // per channel, 8.8: the darkening ratio's share (skinShading)
    cv::Point cropAt_;         // where the model's crop (the ratio's extent) starts in Btemp
    cv::Size cropPad_;         // Btemp's size less the crop's (the margins around it)
    cv::Mat masks_;            // Liu: ERI support, transfer mask, alpha in Btemp geometry (8UC3)
    std::unique_ptr<TargetWarp> warp_;  // heap: keeps the synthesizer movable and cheap to move
    CachedMaps source_;        // the model's shape in Btemp -> the target region
    CachedMaps targetSelf_;    // the target image -> its region (Liu)
    std::optional<RatioTransfer> transfer_;
    std::vector<cv::Vec3i> ratioSpans_;  // per Btemp row (y, x0, x1) where the ratio may differ from 1
    std::optional<MouthCavity> mouth_;
    std::optional<EyeLids> lids_;
    // Liu: the performer's neutral.
    std::optional<PerformerFrame> performerNeutral_;
    std::vector<Point> performerControl_;
    CachedMaps performer_;
    // Per-frame scratch.
    std::vector<float> coefficients_;
    cv::Mat ratio_, ratioEri16_, ratio16_, frame4_, mapX_, mapY_, warped_;
    cv::Mat liuA_, liuA1_, liuB_, liuMasks_;
    std::vector<Point> control_;
    cv::Rect touched_;
    // The FAPs and (clamped) head of the last warped face, which warped_ holds (FTD, Geometry).
    struct Last {
        mpeg4::FapVector faps, geometry;  // as given (the texture's), and the mesh's
        HeadPose head;
    };
    std::optional<Last> last_;
};

}  // namespace ftd::synth
