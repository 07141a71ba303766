#pragma once
// How a performer's expression ratio image is applied to another face.
//
// Multiplying a performer's ratio straight onto someone else prints the performer's speculars,
// eye highlights, lip outlines and colour casts onto them (FINDINGS.md, pitfall 6). The ratio is
// therefore conditioned before use, in this order:
//   1. one luminance ratio (or a ratio per channel, or the model's ratio untouched: Raw);
//   2. its deviation from 1 is kept only where the model measured it (the ERI support), then
//      smoothed by a Gaussian, as the ratio-image literature does against alignment noise;
//   3. global gain normalisation: divided by its mean over the face (per channel in colour mode),
//      so that exposure and lighting drift of the performer's clip do not transfer, only local
//      shading does;
//   4. faded to 1 by the transfer mask: the model's face mask with wider, feathered holes at the
//      eyes and the mouth interior, a fade in from the face outline (hair and background move in
//      and out there), and a skin weight that drops where the performer's neutral is much darker
//      than its face (hair over the forehead, brows, nostrils), that hair grown above the brows
//      (a fringe's edge moves);
//   5. divided by the same ratio predicted for the visitor's neutral (zero FAPs), so that a calm
//      face gets the portrait's own texture: what the model predicts at rest is its bias (the
//      mean of its training expressions, the performer's fringe moving), not an expression;
//   6. limited to [minRatio, maxRatio].
// Each choice was measured on contact sheets and on the frame-to-frame flicker of the face's mean
// intensity (franck and d3 driving the Mona Lisa): see the options' comments.
// Steps 1-2 are linear in the eigenERI coefficients, so RatioTransfer folds them into the basis
// once and a frame costs one small matrix-vector product. conditionRatio() does the same on
// images (Liu's method measures its ratio on images every frame).
//
// Thread-safety: a built RatioTransfer is immutable; ratio() may run concurrently with distinct
// outputs.

#include <array>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "core/ftd/model.hpp"
#include "core/mpeg4/fapu.hpp"
#include "core/mpeg4/faps.hpp"

namespace ftd::synth {

enum class RatioMode {
    Raw,     // the model's ratio as is (the performer's own face: self-reenactment)
    Luma,    // one luminance ratio for all channels
    Colour,  // a ratio per channel, each gain-normalised (local colour changes transfer)
};

const char *toString(RatioMode mode);
Result<RatioMode> parseRatioMode(const std::string &text);

struct TransferOptions {
    RatioMode mode = RatioMode::Luma;
    // px at crop resolution; 0 = no smoothing. At 2 d3's frown lines still transfer (softened);
    // at 4 they wash out.
    double blurSigma = 2.0;
    // The broad part of the ratio is the performer's lighting, not their skin: a cheek that
    // turns from the performer's lamp as the mouth opens darkened a lit portrait's cheek by a
    // quarter, as a grey smear (d18 x s4). What varies over more than this many eye distances
    // (a Gaussian's sigma; normalised by the support near its edges) is taken out, so folds,
    // wrinkles and creases pass and broad shading does not (0 keeps it).
    double broadSigma = 0.12;
    // Flicker of the Mona Lisa's face driven by franck: 0.00098 without, 0.00066 with
    // (geometry-only: 0.00056).
    bool normaliseGain = true;
    // Limits of the applied ratio: a safety net. With the steps above 99% of face pixels stay
    // within [0.76, 1.24] on d3 and [0.82, 1.10] on franck, and the limits are never reached.
    double minRatio = 0.5;
    double maxRatio = 2.0;
    // The transfer mask's holes, grown beyond the model mask's by these fractions of the eye
    // distance and feathered: eyelid and lip-edge ratios are mostly the performer's own
    // highlights and landmark slips.
    double eyeMargin = 0.10;
    double mouthMargin = 0.06;
    double holeFeather = 0.04;
    // The ratio also fades in from the face outline over this many eye distances: along the
    // hairline and the jaw the performer's ratio is mostly hair and background moving in and out
    // of the mask (bright corners at the forehead on d3).
    double edgeMargin = 0.20;
    // Where the performer's neutral face is much darker than its median (hair over the
    // forehead, brows, nostrils), the ratio is hair moving, not skin shading: it fades out
    // between these fractions of the median luminance (0 disables).
    double skinLow = 0.55, skinHigh = 0.75;
    // Above the brows the performer's hair also moves over skin that is bare at the neutral: a
    // fringe's edge shifts with the head and the brows, and its ratio is a streak along that edge
    // (franck's fringe printed diagonal streaks on Einstein's forehead). There the hair found by
    // the skin weight is grown by this many eye distances (0 disables, and so does skinHigh 0);
    // below the brows it is not, so the glabella and the nostrils keep their folds. Measured with
    // the texture report and the frames (demo model, 6 pairs, gain 2): 0.2 takes the streaks off
    // the foreheads of s42 and Einstein (s12); 0.1 leaves half of them. The forehead's texture
    // falls from 1.3-2.9 to 0.6-1.6 grey levels (what went was the streaks), the face's from 3.30
    // to 3.02 on average. At 0.2 the fringe's thin, light tips (which the skin weight does not take
    // for hair) still printed a curl high on Einstein's forehead and a blob on s42's with the yawns
    // of d18; 0.3 takes them off (the whole follow matrix: forehead texture on the expressive
    // fifth 1.16 -> 0.65 grey levels on average, the face's 2.98 -> 2.82, the follow report
    // unchanged: 361 of 651 feature-pairs in its bar both ways).
    double hairMargin = 0.3;
    // Step 5: the ratio is relative to the model's own prediction at zero FAPs (exactly 1 at
    // the visitor's neutral). Off for Raw, the model's ratio as learnt.
    bool restIsOne = true;
    // Texture strength (Synthesizer::render): the ratio's deviation from 1 is scaled by
    // textureGain * smoothstep(gateLow, gateHigh, e), e = expressionEnergy() of the frame's FAPs:
    // the texture comes with the expression, and a face near rest (tracking noise, a visitor's
    // resting half-smile) gets none. gateHigh <= gateLow: no gate. Measured with the texture
    // report (ftd-synth --report) on d3 x s1 and d14 x s12 (Einstein), the demo model: without
    // gain and gate the face's texture was 2.94 / 2.43 grey levels on the most expressive fifth
    // of the frames and 1.25 / 1.81 on the calmest (it hardly grew with the expression); with
    // 1.3 and 0.02..0.10, 3.84 / 3.11 and 0.00 / 0.35. Calm frames of those clips have an
    // energy of 0.02-0.03, clear expressions 0.1-0.5. The gain was 1.3 while a higher one crumpled
    // foreheads along the model performer's fringe; with the hair margin (above) 2 passes: the
    // face's texture on the most expressive fifth is 2.6-3.7 grey levels on six pairs (mean 3.02;
    // 1.9-2.7, mean 2.21 at 1.3 without the margin). 2.4 reached a mean of 3.58 but its folds
    // on a strongly lit painted cheek (s4) read as a pale, blue-grey patch; with the folds in the
    // portrait's own hue (SynthOptions::portraitShading) 2.5 shows no such patch on the sheets
    // of all seven portraits (d14, d18, d3), and over the follow matrix (hair margin 0.3) the
    // expressive fifth is 3.45 grey levels on average against 2.82 at 2 (21 of 56 pairs at 3.5
    // or more, against 4); dlib's fit of the eyes moves with the stronger folds around them
    // (eye_both in the follow bar 28 -> 25 of 56 pairs; all features 361 -> 352 of 651). These
    // levels were with the darkening rounded towards the darker; rounded to the nearest (now),
    // the default's is 3.34 (17 pairs at 3.5 or more).
    double textureGain = 2.5;
    double gateLow = 0.02, gateHigh = 0.10;
    // The gate per region of the face (forehead, eyes, cheeks, mouth: texture::localRegions(),
    // blended by their feathered masks): the forehead's gate opens with the brows' own energy
    // and the eyes' (the glabella and the skin around the eyes) with the brows' or the lids',
    // when it is larger than the face's (regionExpressionEnergy()); false: one gate for the
    // whole face on expressionEnergy(). Why: a frown, the expression richest in wrinkles (the
    // glabella's folds), moves only the brows and the lids, so the whole face's energy stays
    // low (d3's frowns: 0.025-0.067) and the one gate let 1-63% of their texture through (22% at
    // their median), while a yawn's jaw opened it fully. Measured and not kept: gates on each
    // region's own groups alone (they took the forehead's lines off surprises whose brows dlib
    // reads as hardly raised) and gates for the cheeks and the mouth on the lips' and the nose's
    // groups (a child talking printed grey smudges on a cartoon's cheeks). A blink opens the
    // eyes' gate, as a squint does: the eyes themselves are out of the transfer mask.
    bool gatePerRegion = true;

    // The model's ratio untouched (the same face it was learnt on): no smoothing, no gain
    // normalisation, the model's mask and its training clamp.
    static TransferOptions raw(const texture::FtdModel &model);
};

// How far FAPs carry a face: the sum over FAPs of (displacement / eye distance)^2, with the
// displacements in `fapus` (each FAP's FAPU over 1024 of the eye separation). Face-independent;
// 0 at rest; about 0.02 on a calm visitor's frames, 0.1-1 on clear expressions.
double expressionEnergy(const mpeg4::FapVector &faps, const mpeg4::Fapus &fapus);

// The strength of the texture for a frame of energy `e` (TransferOptions::textureGain, gate).
double textureStrength(const TransferOptions &options, double e);

// The regions the texture is gated in: texture::localRegions()'s, in its order.
constexpr std::size_t kTextureRegions = 4;
using RegionStrengths = std::array<float, kTextureRegions>;

// The expression's energy per region (forehead, eyes, cheeks, mouth), on the scale of
// expressionEnergy(). A group's energy is its FAPs' mean squared displacement in eye distances
// times the number of FAPs: what the face's would be if every FAP moved as the group's do. The
// forehead gets the larger of the face's and the brows' (MPEG-4 group 4, FAPs 31-38); the eyes
// the largest of those and the lids' (group 3, FAPs 19-22); the cheeks and the mouth the face's,
// which their FAPs (jaw, lips, nose: 19 of the 31) dominate.
std::array<double, kTextureRegions> regionExpressionEnergy(const mpeg4::FapVector &faps,
                                                           const mpeg4::Fapus &fapus);

// The texture's strength per region for a frame: textureStrength() of each region's energy when
// options.gatePerRegion, else of expressionEnergy() for all four.
RegionStrengths textureStrengths(const TransferOptions &options, const mpeg4::FapVector &faps,
                                 const mpeg4::Fapus &fapus);

// The transfer mask at crop resolution (CV_32FC1 in [0,1]): the model's mask times the feathered
// eye and mouth holes of the options, the fade from the face outline and the skin weight (Raw:
// the model's mask).
cv::Mat transferMask(const texture::FtdModel &model, const TransferOptions &options);

class RatioTransfer {
public:
    // Requires a finalised model. Fails (InvalidArgument) on options out of range.
    static Result<RatioTransfer> create(const texture::FtdModel &model, const TransferOptions &options);

    int channels() const { return channels_; }
    cv::Size size() const { return size_; }  // ERI resolution

    // The conditioned ratio (CV_32FC(channels()), size()) from eigenERI coefficients
    // (components() of them). `out` is (re)allocated when needed; pixels outside the transfer
    // mask are exactly 1.
    // `strength` scales the deviation from 1 (TransferOptions::textureGain and the gate), the
    // same in every region.
    void ratio(const float *coefficients, cv::Mat &out, float strength = 1.0f) const;
    // The same with a strength per region (textureStrengths()), blended at each pixel by the
    // regions' feathered masks (which sum to 1).
    void ratio(const float *coefficients, cv::Mat &out, const RegionStrengths &strengths) const;
    int components() const { return static_cast<int>(basis_.cols()); }

    const cv::Mat &mask() const { return mask_; }  // transfer mask at ERI resolution

private:
    RatioTransfer() = default;
    int channels_ = 1;
    cv::Size size_;
    TransferOptions options_;
    cv::Mat mask_;
    std::vector<int> pixels_;  // offsets of the transfer mask's support
    std::vector<float> weight_;  // its mask value per support pixel
    std::vector<std::array<float, kTextureRegions>>
        regionWeight_;  // per support pixel, the regions' masks
    // Deviation from 1 on the support, after luminance and smoothing: mean_ + basis_ * c,
    // rows = pixel * channels + channel.
    Eigen::VectorXf mean_;
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> basis_;
    // Per channel: the masked mean of the deviation, gainMean_ + gainBasis_ * c.
    Eigen::VectorXf gainMean_;
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> gainBasis_;
    // Per row: 1 / the gain-normalised ratio at zero FAPs (restIsOne), else empty.
    Eigen::VectorXf restInverse_;
    // The ratio before the mask and the limits, per support row: (1 + v) * gain.
    void unmasked(const Eigen::Ref<const Eigen::VectorXf> &c, Eigen::VectorXf &out) const;
};

// The same conditioning on images: `raw` is a ratio image (CV_32FC3, or C1), `neutral` the
// performer's neutral face in the same geometry (CV_32FC3 in [0,1]; luminance weights),
// `support` where raw was measured and `mask` the transfer mask (CV_32FC1, same size).
// `sigma` is the smoothing in pixels of these images and `broad` TransferOptions::broadSigma in
// them; epsilon as in the ERI (model.eri.epsilon). Returns CV_32FC1 (Luma) or CV_32FC3.
cv::Mat conditionRatio(const cv::Mat &raw, const cv::Mat &neutral, const cv::Mat &support,
                       const cv::Mat &mask, const TransferOptions &options, double sigma,
                       double epsilon, double broad = 0);

}  // namespace ftd::synth
