#include "core/synth/synthesizer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>

#include <opencv2/imgproc.hpp>

#include "core/ftd/face_geometry.hpp"
#include "core/geometry/piecewise_affine.hpp"
#include "core/synth/composite_alpha.hpp"
#include "core/synth/skin.hpp"

namespace ftd::synth {

const char *toString(Method method) {
    switch (method) {
        case Method::Ftd: return "ftd";
        case Method::Geometry: return "geometry";
        case Method::Liu: return "liu";
    }
    return "?";
}

Result<Method> parseMethod(const std::string &text) {
    if (text == "ftd") return Method::Ftd;
    if (text == "geometry") return Method::Geometry;
    if (text == "liu") return Method::Liu;
    return makeError(ErrorCode::InvalidArgument, "expected ftd, geometry or liu, got '" + text + "'");
}

namespace {

// Highlights roll off instead of clipping: what the ratio adds above the knee (or above the
// pixel's own brightest channel, if higher) is compressed smoothly into what is left below 255,
// as base + room * t / (1 + t) with t the overshoot in units of the room, and the pixel scaled as
// a whole, so its hue stays (clipping the red of a yellow skin alone turns a brightened cheek
// grey-blue) and a brightened highlight keeps its gradient instead of going flat. A pixel the
// ratio does not brighten is left as it is. `v` is in 1/256 grey levels.
constexpr unsigned kKnee = 224;
inline void rollOff(unsigned &v0, unsigned &v1, unsigned &v2, unsigned before) {
    const unsigned m = std::max({v0, v1, v2});
    const unsigned base = std::max(kKnee, before);
    if (m <= base << 8) return;  // the common case: one compare
    const float room = static_cast<float>(255 - base) * 256.0f;
    const float over = static_cast<float>(m - (base << 8));
    const float out = static_cast<float>(base << 8) + (room > 0 ? room * over / (room + over) : 0.0f);
    const float k = out / static_cast<float>(m);
    v0 = static_cast<unsigned>(static_cast<float>(v0) * k);
    v1 = static_cast<unsigned>(static_cast<float>(v1) * k);
    v2 = static_cast<unsigned>(static_cast<float>(v2) * k);
}

inline void store(uchar *o, unsigned v0, unsigned v1, unsigned v2) {
    o[0] = static_cast<uchar>(std::min(255u, (v0 + 128) >> 8));
    o[1] = static_cast<uchar>(std::min(255u, (v1 + 128) >> 8));
    o[2] = static_cast<uchar>(std::min(255u, (v2 + 128) >> 8));
}

// B' = Btemp * R along the spans (the rest of `out` already holds Btemp), alpha kept; the ratio
// covers the model's crop, which starts at `at` in Btemp. The ratio
// is in 8.8 fixed point (R <= 16 fits in 16 bits), so a pixel costs integer work only. A
// luminance ratio under 1 darkens channel c by 1 + shade_c (R - 1) (8.8; SynthOptions::
// portraitShading), one over 1 brightens the three alike.
void multiplyRatio(const cv::Mat &btemp, const cv::Mat &ratio16, cv::Point at,
                   const std::vector<cv::Vec3i> &spans, cv::Mat &out, const cv::Vec3i &shade) {
    const bool luma = ratio16.channels() == 1;
    for (const cv::Vec3i &sp : spans) {
        const int y = sp[0];
        const uchar *b = btemp.ptr<uchar>(y);
        const std::uint16_t *r = ratio16.ptr<std::uint16_t>(y - at.y);
        uchar *o = out.ptr<uchar>(y);
        for (int x = sp[1]; x <= sp[2]; ++x) {
            const unsigned b0 = b[3 * x], b1 = b[3 * x + 1], b2 = b[3 * x + 2];
            const int xr = x - at.x;
            unsigned v0, v1, v2;  // 1/256 grey levels
            if (luma) {
                const unsigned k = r[xr];
                if (k >= 256) {
                    v0 = b0 * k, v1 = b1 * k, v2 = b2 * k;
                } else {
                    // Rounded to the nearest 1/256: most of the face's pixels are within a few
                    // 1/256 of 1, and rounding the factor down or up moved the texture report's
                    // grey levels by 4-5% over the follow matrix.
                    const int e = 256 - static_cast<int>(k);  // how far under 1, > 0
                    v0 = b0 * static_cast<unsigned>(std::max(0, 256 - ((shade[0] * e + 128) >> 8)));
                    v1 = b1 * static_cast<unsigned>(std::max(0, 256 - ((shade[1] * e + 128) >> 8)));
                    v2 = b2 * static_cast<unsigned>(std::max(0, 256 - ((shade[2] * e + 128) >> 8)));
                }
            } else {
                v0 = b0 * r[3 * xr], v1 = b1 * r[3 * xr + 1], v2 = b2 * r[3 * xr + 2];
            }
            rollOff(v0, v1, v2, std::max({b0, b1, b2}));
            store(o + 4 * x, v0, v1, v2);
        }
    }
}

// How far Btemp reaches around the face hull (FPs, forehead, cheeks), in eye distances: a yawn
// drops the chin by up to about a third of an eye distance, and the warp samples the skin and
// the composite's fade below it from under the neutral chin.
constexpr double kBtempMargin = 0.6;

struct Margins {
    int left = 0, top = 0, right = 0, bottom = 0;  // Btemp pixels, >= 0
};

// Btemp's margins beyond the model's crop.
Margins btempMargins(const std::vector<Point> &control, cv::Size crop, double sx, double sy) {
    const double m = kBtempMargin * texture::controlEyeDistance(control);
    double x0 = 0, y0 = 0, x1 = crop.width, y1 = crop.height;
    const std::size_t hull = mpeg4::kFpCount + texture::kForeheadCount + texture::kCheekCount;
    for (std::size_t i = 0; i < hull; ++i) {
        x0 = std::min(x0, control[i].x - m), x1 = std::max(x1, control[i].x + m);
        y0 = std::min(y0, control[i].y - m), y1 = std::max(y1, control[i].y + m);
    }
    auto px = [](double v, double s) { return static_cast<int>(std::ceil(v * s)); };
    return {px(-x0, sx), px(-y0, sy), px(x1 - crop.width, sx), px(y1 - crop.height, sy)};
}

}  // namespace

Result<Synthesizer> Synthesizer::create(std::shared_ptr<const texture::FtdModel> model, TargetFace target,
                                        const SynthOptions &o) {
    if (!model || model->mask.empty() || model->neutralControl.size() != texture::kControlCount) {
        return makeError(ErrorCode::InvalidArgument, "the synthesizer needs a complete FTD model");
    }
    if (target.image.empty() || target.control.size() != texture::kControlCount || target.region.empty()) {
        return makeError(ErrorCode::InvalidArgument, "the synthesizer needs an enrolled target (see enrolTarget)");
    }
    if (!(o.oversample >= 0.25 && o.oversample <= 4)) {
        return makeError(ErrorCode::InvalidArgument, "oversample must be within 0.25..4");
    }
    if (!(o.maxRollDegrees >= 0 && o.maxRollDegrees <= 30)) {
        return makeError(ErrorCode::InvalidArgument, "the largest head roll must be within 0..30 degrees");
    }
    if (!(o.maxYawDegrees >= 0 && o.maxYawDegrees <= 30)) {
        return makeError(ErrorCode::InvalidArgument, "the largest head yaw must be within 0..30 degrees");
    }
    if (!(o.maxPitchDegrees >= 0 && o.maxPitchDegrees <= 30)) {
        return makeError(ErrorCode::InvalidArgument, "the largest head pitch must be within 0..30 degrees");
    }
    if (!(o.featherSigma >= 0 && o.featherSigma <= 0.5)) {
        return makeError(ErrorCode::InvalidArgument, "composite feather must be within 0..0.5 eye distances");
    }
    Synthesizer s;
    s.model_ = std::move(model);
    s.target_ = std::move(target);
    s.options_ = o;
    const texture::FtdModel &m = *s.model_;
    const cv::Size crop = m.layout.size;

    // Step 1: Btemp, the target in the model's neutral shape, at the target's scale. The shape
    // is scaled with resize()'s pixel-centre convention so the ratio image, resized to Btemp,
    // lands on the same pixels.
    const double scale = o.oversample * s.target_.eyeDistance / texture::controlEyeDistance(m.neutralControl);
    const cv::Size cropSize(std::max(8, static_cast<int>(std::lround(crop.width * scale))),
                            std::max(8, static_cast<int>(std::lround(crop.height * scale))));
    const double sx = static_cast<double>(cropSize.width) / crop.width,
                 sy = static_cast<double>(cropSize.height) / crop.height;
    s.scale_ = 0.5 * (sx + sy);
    // Btemp reaches beyond the model's crop where the face comes near its edge: the demo model's
    // chin is on the crop's last row, and the neck below a dropped chin, with the chin's shadow
    // on it, sampled outside Btemp and was cut off in a straight line under the chin.
    const Margins pad = btempMargins(m.neutralControl, crop, sx, sy);
    const cv::Size size(pad.left + cropSize.width + pad.right,
                        pad.top + cropSize.height + pad.bottom);
    s.cropAt_ = {pad.left, pad.top};
    // Where the ratio darkens, the portrait's skin deepens as its own shadows do (skin.hpp).
    if (o.portraitShading) {
        const cv::Vec3f w = skinShading(s.target_.image, s.target_.fps);
        for (int c = 0; c < 3; ++c) s.shade_[c] = cvRound(256 * w[c]);
    }
    s.cropPad_ = size - cropSize;
    std::vector<Point> shape;
    for (const Point &p : m.neutralControl) {
        shape.push_back(
            {sx * (p.x + 0.5) - 0.5 + s.cropAt_.x, sy * (p.y + 0.5) - 0.5 + s.cropAt_.y});
    }
    {
        const geometry::PiecewiseAffineWarp toShape(shape, m.triangles, size);
        cv::Mat mx, my;
        toShape.maps(s.target_.control, mx, my);
        // Once per target, so bicubic: the per-frame warp resamples Btemp a second time.
        cv::remap(s.target_.image, s.btemp_, mx, my, cv::INTER_CUBIC, cv::BORDER_REPLICATE);
    }
    const double feather = o.featherSigma * s.target_.eyeDistance;  // target pixels
    // The portrait's lower jaw line (iBUG 4-12, round the chin) in Btemp: all of it or none (a
    // partial line would bend the hull). The points near the ears may lie outside the mesh (the
    // far side of a three-quarter face) and are not needed.
    std::vector<Point> jaw;
    if (s.target_.jaw.size() == 17) {
        for (std::size_t k = 4; k <= 12; ++k) {
            const auto q = geometry::carryThroughMesh(s.target_.jaw[k], s.target_.control, shape, m.triangles);
            if (!q) break;
            jaw.push_back(*q);
        }
        if (jaw.size() != 9) jaw.clear();
    }
    const cv::Mat alpha = compositeAlpha(shape, jaw, size, feather * o.oversample);
    cv::Mat planes[4];
    cv::split(s.btemp_, planes);
    planes[3] = alpha;
    cv::merge(planes, 4, s.btemp4_);
    s.frame4_ = s.btemp4_.clone();

    // Step 4's warp: from the model's shape in Btemp into the target's region.
    s.warp_ = std::make_unique<TargetWarp>(s.target_, m.triangles, 4 * feather + 2);
    s.source_ = s.warp_->cache(shape);

    if (o.method != Method::Geometry) {
        auto t = RatioTransfer::create(m, o.transfer);
        if (!t) return t.error();
        s.transfer_ = std::move(*t);
        // Per row of Btemp, the span where the ratio may differ from 1 (its support, resized,
        // grown by a pixel for the interpolation).
        cv::Mat support = s.transfer_->mask() > 1e-4f, big;
        cv::resize(support, big, cropSize, 0, 0, cv::INTER_LINEAR);
        cv::dilate(big, big, cv::Mat::ones(3, 3, CV_8UC1));
        for (int y = 0; y < cropSize.height; ++y) {
            const uchar *row = big.ptr<uchar>(y);
            int x0 = -1, x1 = -1;
            for (int x = 0; x < cropSize.width; ++x) {
                if (!row[x]) continue;
                if (x0 < 0) x0 = x;
                x1 = x;
            }
            if (x0 >= 0)
                s.ratioSpans_.push_back({y + s.cropAt_.y, x0 + s.cropAt_.x, x1 + s.cropAt_.x});
        }
        s.coefficients_.resize(static_cast<std::size_t>(m.pca.components()));
    }
    if (o.method == Method::Liu) {
        // The ERI support, the transfer mask and the composite alpha in Btemp's geometry.
        cv::Mat support, mask;
        cv::Mat sup8 = m.mask > 0.02f;
        cv::resize(sup8, support, cropSize, 0, 0, cv::INTER_LINEAR);
        cv::Mat tm;
        transferMask(m, o.transfer).convertTo(tm, CV_8U, 255);
        cv::resize(tm, mask, cropSize, 0, 0, cv::INTER_LINEAR);
        for (cv::Mat *c : {&support, &mask}) {
            cv::copyMakeBorder(*c, *c, pad.top, pad.bottom, pad.left, pad.right,
                               cv::BORDER_CONSTANT, 0);
        }
        cv::Mat ch3[3] = {support, mask, alpha};
        cv::merge(ch3, 3, s.masks_);
        s.targetSelf_ = s.warp_->cache(s.target_.control);
    }
    if (o.mouthCavity) s.mouth_ = MouthCavity::create(s.target_);
    if (o.eyeLids) s.lids_ = EyeLids::create(s.target_);
    s.control_ = s.target_.control;
    return s;
}

Result<void> Synthesizer::setPerformerNeutral(const PerformerFrame &neutral) {
    if (neutral.image.empty() || neutral.image.type() != CV_8UC3) {
        return makeError(ErrorCode::InvalidArgument, "the performer's neutral frame must be an 8-bit BGR image");
    }
    if (auto f = mpeg4::measureFapus(neutral.fps); !f) {
        return makeError(ErrorCode::Degenerate, "the performer's neutral frame: " + f.error().message);
    }
    performerNeutral_ = PerformerFrame{neutral.image.clone(), neutral.fps};
    performerControl_ = texture::neutralControlPoints(neutral.fps);
    performer_ = warp_->cache(performerControl_);
    return {};
}

void Synthesizer::renderFtd(const mpeg4::FapVector &faps) {
    model_->predictCoefficients(faps, coefficients_.data());
    transfer_->ratio(coefficients_.data(), ratio_,
                     textureStrengths(options_.transfer, faps, target_.fapus));
    ratio_.convertTo(ratioEri16_, CV_16U, 256.0);
    const cv::Size crop(btemp_.cols - cropPad_.width, btemp_.rows - cropPad_.height);
    cv::resize(ratioEri16_, ratio16_, crop, 0, 0, cv::INTER_LINEAR);
    multiplyRatio(btemp_, ratio16_, cropAt_, ratioSpans_, frame4_, shade_);
}

Result<void> Synthesizer::renderLiu(const PerformerFrame &current) {
    auto a1Control = texture::frameControlPoints(current.fps, performerNeutral_->fps, performerControl_);
    if (!a1Control) return a1Control.error();
    // Ã, Ã' and B̃: the performer's neutral, current frame and the target, in B's new geometry.
    warp_->maps(performer_, mapX_, mapY_);
    cv::remap(performerNeutral_->image, liuA_, mapX_, mapY_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    warp_->maps(*a1Control, mapX_, mapY_);
    cv::remap(current.image, liuA1_, mapX_, mapY_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    warp_->maps(targetSelf_, mapX_, mapY_);
    cv::remap(target_.image, liuB_, mapX_, mapY_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    warp_->maps(source_, mapX_, mapY_);
    cv::remap(masks_, liuMasks_, mapX_, mapY_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));

    const texture::FtdModel &m = *model_;
    const float eps = static_cast<float>(m.eri.epsilon);
    const float lo = static_cast<float>(m.eri.minRatio), hi = static_cast<float>(m.eri.maxRatio);
    cv::Mat a, a1, raw, support, mask, planes[3];
    liuA_.convertTo(a, CV_32F, 1.0 / 255);
    liuA1_.convertTo(a1, CV_32F, 1.0 / 255);
    cv::divide(a1 + cv::Scalar::all(eps), a + cv::Scalar::all(eps), raw);
    raw = cv::min(cv::max(raw, lo), hi);
    cv::split(liuMasks_, planes);
    planes[0].convertTo(support, CV_32F, 1.0 / 255);
    planes[1].convertTo(mask, CV_32F, 1.0 / 255);
    const double sigma = options_.transfer.blurSigma * target_.eyeDistance / texture::controlEyeDistance(m.neutralControl);
    const double broad = options_.transfer.broadSigma * target_.eyeDistance;
    ratio_ = conditionRatio(raw, a, support, mask, options_.transfer, sigma, m.eri.epsilon, broad);
    // B' = R * B̃, with the composite alpha.
    warped_.create(liuB_.size(), CV_8UC4);
    const int ch = ratio_.channels();
    for (int y = 0; y < liuB_.rows; ++y) {
        const uchar *b = liuB_.ptr<uchar>(y), *al = liuMasks_.ptr<uchar>(y);
        const float *r = ratio_.ptr<float>(y);
        uchar *o = warped_.ptr<uchar>(y);
        for (int x = 0; x < liuB_.cols; ++x) {
            unsigned v[3];  // the same fixed point and highlight roll-off as FTD
            for (int c = 0; c < 3; ++c) {
                const float k = std::min(16.0f, r[ch == 1 ? x : 3 * x + c]);
                v[c] = b[3 * x + c] * static_cast<unsigned>(k * 256.0f + 0.5f);
            }
            rollOff(v[0], v[1], v[2], std::max({b[3 * x], b[3 * x + 1], b[3 * x + 2]}));
            store(o + 4 * x, v[0], v[1], v[2]);
            o[4 * x + 3] = al[3 * x + 2];
        }
    }
    return {};
}

mpeg4::FapVector retargetedBySize(const mpeg4::FapVector &faps, const SynthOptions &options,
                                  const mpeg4::Fapus &performer, const mpeg4::Fapus &target) {
    mpeg4::FapVector out = faps;
    if (options.mouthByEyeSeparation) out = mpeg4::mnsByEyeSeparation(out, performer, target);
    if (options.lidsByEyeSeparation) out = mpeg4::lidsByEyeSeparation(out, performer, target);
    if (options.browsByEyeSeparation) out = mpeg4::ensByEyeSeparation(out, performer, target);
    return out;
}

Result<void> Synthesizer::render(const mpeg4::FapVector &faps, cv::Mat &frame, const PerformerFrame *current) {
    return render(faps, frame, current, HeadPose{});
}

Result<void> Synthesizer::render(const mpeg4::FapVector &faps, cv::Mat &frame, const PerformerFrame *current,
                                 const HeadPose &head) {
    if (!std::isfinite(head.roll) || !std::isfinite(head.yaw) || !std::isfinite(head.pitch)) {
        return makeError(ErrorCode::InvalidArgument, "a head angle (roll, yaw or pitch) is not finite");
    }
    for (double v : faps) {
        if (!std::isfinite(v)) return makeError(ErrorCode::InvalidArgument, "a FAP value is not finite");
    }
    if (options_.method == Method::Liu) {
        if (!performerNeutral_) return makeError(ErrorCode::InvalidArgument, "Liu's method needs the performer's neutral frame (setPerformerNeutral)");
        if (!current || current->image.empty() || current->image.type() != CV_8UC3) {
            return makeError(ErrorCode::InvalidArgument, "Liu's method needs the performer's current frame (8-bit BGR) with its FPs");
        }
    }
    if (frame.empty() || frame.size() != target_.image.size() || frame.type() != CV_8UC3) frame = target_.image.clone();
    constexpr double kRad = 3.14159265358979323846 / 180;
    const double maxRoll = options_.maxRollDegrees * kRad, maxYaw = options_.maxYawDegrees * kRad;
    const double maxPitch = options_.maxPitchDegrees * kRad;
    const HeadPose shown{std::clamp(head.roll, -maxRoll, maxRoll), std::clamp(head.yaw, -maxYaw, maxYaw),
                         std::clamp(head.pitch, -maxPitch, maxPitch)};
    // The warped face depends on the FAPs and the head alone (FTD, Geometry): the same as at the
    // last render (the avatar at rest with nobody there, once the easing has reached exactly 0)
    // is that picture again, so only the composite and the lids and mouth are redone.
    mpeg4::FapVector geometry = options_.response.apply(faps);
    if (current && current->fapus) {
        geometry = retargetedBySize(geometry, options_, *current->fapus, target_.fapus);
    }
    const bool again = options_.method != Method::Liu && last_ && last_->faps == faps &&
                       last_->geometry == geometry && last_->head.roll == shown.roll &&
                       last_->head.yaw == shown.yaw && last_->head.pitch == shown.pitch;
    if (!again) {
        control_ = warp_->movedControl(geometry, shown);
        warp_->setDestination(control_);
    }
    const cv::Rect &region = warp_->region();
    touched_ = touched_.empty() ? region : (touched_ | region);
    if (options_.method == Method::Liu) {
        if (auto r = renderLiu(*current); !r) return r;
    } else if (!again) {
        if (options_.method == Method::Ftd) renderFtd(faps);
        warp_->maps(source_, mapX_, mapY_);
        cv::remap(options_.method == Method::Ftd ? frame4_ : btemp4_, warped_, mapX_, mapY_, cv::INTER_LINEAR,
                  cv::BORDER_CONSTANT, cv::Scalar::all(0));
        last_ = Last{faps, geometry, shown};
    }
    cv::Mat out = frame(region);
    compositeRegion(warped_, target_.image(region), out);
    if (mouth_ || lids_) {
        mpeg4::FeaturePoints moved;
        for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) moved[i] = control_[i];
        if (lids_) lids_->draw(moved, frame, &touched_);
        if (mouth_ && current && !current->image.empty()) mouth_->draw(moved, frame, current->image, current->fps, &touched_);
        else if (mouth_) mouth_->draw(moved, frame, &touched_);
    }
    return {};
}

Result<cv::Mat> Synthesizer::render(const mpeg4::FapVector &faps, const PerformerFrame *current) {
    cv::Mat frame = target_.image.clone();
    if (auto r = render(faps, frame, current); !r) return r.error();
    return frame;
}

}  // namespace ftd::synth
