#pragma once
// How much of what the FAPs move a landmarker reads back off a target's avatar, and the gains
// that make the two agree: measured once per target, at enrolment.
//
// A piecewise-affine warp moves a portrait's FPs exactly where the FAPs put them, yet dlib's
// 68-point fit of the picture reads a fraction of it, and a fraction that depends on the
// portrait: of the brows' rise and fall 0.24-0.73, of the mouth's widening and narrowing
// 0.19-0.64, of the corners' rise 0.35-0.82, of the lips parting 0.40-1.28, of a raised upper
// lid 0.53-0.94 (the six portraits
// and the Mona Lisa of ../shared/data, the probes below). A fit regresses towards its mean
// shape, and a warp moves a feature without the shading the real movement brings (the deepened
// mouth corner, the stretched lid), so the fit sees less of it. The follow report (`ftd-synth
// --report`) measures the avatar against the performer with that fit, so what the visitor does
// reached the avatar at a gain of 0.66 (mouth width) to 0.82 (inner brows), medians over the
// 56 pairs of the follow matrix.
//
// measureResponse renders the target with a few FAP patterns of a plausible size, both ways
// where a feature goes both ways (brows up and down, the mouth wider and narrower, its corners up
// and down; the lips parted with the jaw dropped), fits the landmarker to each render in the face
// box found on the portrait at rest, and compares each feature's change (face_features.hpp:
// inter-ocular distances) with the change the FAPs made to the portrait's FPs. The gain of a
// group is the inverse of that share, bounded; a group whose share reads under `minRead` (the fit
// does not follow it at all: amplifying would be guessing) keeps a gain of 1, as does one that
// jumps about from probe to probe, and between the two the gain's step over 1 is eased in
// (responseGain). The synthesiser multiplies the FAPs of each group by its gain
// before it moves the mesh (SynthOptions::response), and only for the geometry: the texture model
// is asked with the FAPs as measured, the domain it was trained on.
//
// Pure computation with the landmarker given (no I/O); not thread-safe with respect to that
// landmarker; the gains are plain data.

#include <array>
#include <memory>
#include <string>

#include "core/common/result.hpp"
#include "core/face/face_landmarker.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/synth/target.hpp"

namespace ftd::texture {
struct FtdModel;
}

namespace ftd::synth {

struct SynthOptions;

// The FAP groups the response is measured and corrected for.
//
// The closing lids are left out: their FAPs are in IRISD, the portrait's own opening, so a blink
// shuts any eye exactly and a wink shuts one, and the lids are drawn over a closing eye
// (eyelids.hpp), which the fit reads. Amplified towards closing (x1.5 on s1, read 0.65) they
// shut early and stayed shut: the follow report's eye r fell from 0.98 to 0.83 on d3 x s1 and its
// gain too. Raised (a wide-eyed surprise) there is no such end, and the fit reads 0.45-0.65 of a
// raised upper lid on the portraits of ../shared/data: LidsRaised scales FAPs 19 and 20 where
// they raise the lid (negative) and leaves them where they close it.
enum class ResponseGroup {
    Brows,         // raise_*_eyebrow, 31-36
    MouthWidth,    // stretch_*_cornerlip_o, 53-54
    MouthCorners,  // raise_*_cornerlip_o, 59-60
    LipsApart,     // the lips' vertical FAPs: 4, 5, 51, 52, 55-58
    Jaw,           // open_jaw, 3
    LidsRaised,    // close_t_*_eyelid, 19-20, where negative (the upper lids above their rest)
};
constexpr std::size_t kResponseGroupCount = 6;

// How far the gains of a narrowing mouth and of its corners going down have faded, 0..1, for
// FAPs whose inner lips part by `faps`' FAPs 4 and 5: 0 up to kGainFadeFrom MNS of opening
// beyond the rest, 1 from kGainFadeTo, linear between. The width's and the corners' probes are a
// closed mouth's subtle movements. On an open mouth a yawn narrows the mouth and drops its
// corners by 0.3 MNS, and with the gains (up to 1.5) its round O became a tall teardrop with a
// pointed top and no upper lip at its sides (d18 on s42, s1, the cartoon), which dlib reads as
// less open (the follow report's mouth_open gain 0.64 -> 0.76 on d18 x s42 with the fade). A
// smile's widening and rising corners keep their gains however open: faded too, d0's open smile
// lost a quarter of its width's gain (1.11 -> 0.81 on s1) for nothing the eye or the fit gained.
// Not because the fit reads an open mouth's corners better: probed with the lips apart, it reads
// 0.22-0.84 of their movement against 0.37-0.81 closed.
constexpr double kGainFadeFrom = 0.2, kGainFadeTo = 0.6;
double mouthOpenShare(const mpeg4::FapVector &faps);

// How far the whole mouth is carried up (positive) or down, in the corners' FAP units (MNS / 1024):
// the mean rise of the outer lips' middles (FAPs 51, 52), times 1 - mouthOpenShare. The corners'
// probe moves the corners with the lips' middles still, so the gain it gives is for the corners'
// movement against the lips'; the mouth carried down as a whole (a pout with the jaw a little
// down: d18's lips' middles 0.14 and 0.37 MNS down, its corners 0.35) is read as the lips'
// movement is (their probe reads 0.66-1.26 of it), and with the whole of it amplified by 1.5 a
// pout became a beak (s42). On an open mouth the lips' middles part, and their mean is no longer
// where the mouth is carried, so the reference fades out with the same share as the gains.
double mouthCarried(const mpeg4::FapVector &faps);
const char *responseGroupName(ResponseGroup g);  // "brows", "mouth_width", ...

struct ResponseGains {
    std::array<double, kResponseGroupCount> gain = [] {  // 1 for every group, however many
        std::array<double, kResponseGroupCount> ones{};
        ones.fill(1);
        return ones;
    }();
    // The share of the FAPs' movement the landmarker read without a gain (least squares over the
    // probes); 0 where nothing was read (no fit, or no movement).
    std::array<double, kResponseGroupCount> read{};
    std::array<double, kResponseGroupCount> error{};  // the standard error of `read`

    double of(ResponseGroup g) const { return gain[static_cast<std::size_t>(g)]; }
    // The FAPs with each group's values times its gain; the corners' gain applies to their
    // movement beyond mouthCarried, and on an open mouth the gains of a narrowing and of corners
    // going down fade out (mouthOpenShare).
    mpeg4::FapVector apply(const mpeg4::FapVector &faps) const;
    bool identity() const;
    // "brows x1.32 (read 0.76 +- 0.04), mouth_width ..." for a log line.
    std::string describe() const;
};

struct ResponseOptions {
    // A feature the fit over-reads is not toned down (1): the lips parting read 1.1-1.3 of the
    // FAPs on four of the seven portraits (the drawn cavity reads as open), yet in the follow
    // matrix the avatar's mouth opened at a gain of 0.61 (median), from the FAPUs' ratio between
    // performer and portrait, not from the render; a gain of 0.8 there lowered d14 x s42's
    // mouth-opening r from 0.94 to 0.87.
    double minGain = 1.0;
    double maxGain = 1.5;   // ... and one it under-reads amplified at most to this
    double minRead = 0.2;   // a share read under this leaves the group's gain at 1
    double maxError = 0.2;  // ... and so does one whose standard error is over this share of it
    // ... and the gain's step over 1 is eased in over this much more read, and out over this
    // much more relative error. With a hard step, s1's brows went from x1.50 (read 0.47 +- 0.07)
    // to x1.00 (0.45 +- 0.10) and s10's from x1.00 (0.24 +- 0.06) to x1.50 (0.27 +- 0.05) with
    // a change of the warp below the mouth: dlib's fit of the brows moved by a few hundredths,
    // and every brow in the follow matrix of those portraits with it (the outer brows' gain
    // 1.5 -> 1.0 on s1's eight pairs).
    double readRamp = 0.1;
    double errorRamp = 0.1;
};

// A group's gain from its read share and that share's standard error: 1 / read bounded to
// [minGain, maxGain], its step over 1 scaled by min(1, (read - minRead) / readRamp) and by
// min(1, (maxError + errorRamp - error / read) / errorRamp), each held to [0, 1]; 1 when read is
// not positive or a ramp is not. Pure.
double responseGain(double read, double error, const ResponseOptions &bounds = {});

// Requires an enrolled target (enrolTarget) and the model the synthesiser will use; `options`
// as the synthesiser's (their own `response` is ignored: the probes are rendered without gains,
// geometry-only, so the texture's faint shading does not enter). Fails (NotFound) when the
// landmarker finds no face in the target at rest, and with the synthesiser's errors.
Result<ResponseGains> measureResponse(std::shared_ptr<const texture::FtdModel> model,
                                      const TargetFace &target, const SynthOptions &options,
                                      face::FaceLandmarker &landmarker,
                                      const ResponseOptions &bounds = {});

}  // namespace ftd::synth
