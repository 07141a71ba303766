#include "core/synth/ratio_transfer.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/ftd/face_geometry.hpp"
#include "core/ftd/regions.hpp"
#include "core/mpeg4/fap_table.hpp"

namespace ftd::synth {

const char *toString(RatioMode mode) {
    switch (mode) {
        case RatioMode::Raw: return "raw";
        case RatioMode::Luma: return "luma";
        case RatioMode::Colour: return "colour";
    }
    return "?";
}

Result<RatioMode> parseRatioMode(const std::string &text) {
    if (text == "raw") return RatioMode::Raw;
    if (text == "luma") return RatioMode::Luma;
    if (text == "colour" || text == "color") return RatioMode::Colour;
    return makeError(ErrorCode::InvalidArgument, "expected raw, luma or colour, got '" + text + "'");
}

TransferOptions TransferOptions::raw(const texture::FtdModel &model) {
    TransferOptions o;
    o.mode = RatioMode::Raw;
    o.blurSigma = 0;
    o.normaliseGain = false;
    o.minRatio = model.eri.minRatio;
    o.maxRatio = model.eri.maxRatio;
    o.eyeMargin = o.mouthMargin = o.holeFeather = o.edgeMargin = 0;
    o.skinLow = o.skinHigh = 0;
    o.hairMargin = 0;
    o.restIsOne = false;
    o.broadSigma = 0;
    o.textureGain = 1;
    o.gateLow = o.gateHigh = 0;
    return o;
}

namespace {

// BGR luminance weights (ITU-R BT.601, as OpenCV's BGR2GRAY).
constexpr float kLuma[3] = {0.114f, 0.587f, 0.299f};

std::vector<cv::Point> pick(const std::vector<Point> &c, std::initializer_list<mpeg4::FeaturePointId> ids) {
    std::vector<cv::Point> out;
    for (auto id : ids) {
        const Point p = c[*mpeg4::productIndex(id)];
        out.emplace_back(cvRound(p.x), cvRound(p.y));
    }
    return out;
}

// Per-pixel weights turning channel ratios into the luminance ratio of the same two images:
// a_c = w_c (F0_c + eps) / sum_k w_k (F0_k + eps), so that sum_c a_c r_c = L(F_i) / L(F_0).
cv::Mat lumaWeights(const cv::Mat &neutral, double epsilon) {
    cv::Mat a(neutral.size(), CV_32FC3);
    const float eps = static_cast<float>(epsilon);
    for (int y = 0; y < neutral.rows; ++y) {
        const float *f = neutral.ptr<float>(y);
        float *o = a.ptr<float>(y);
        for (int x = 0; x < neutral.cols; ++x) {
            float s = 0;
            for (int c = 0; c < 3; ++c) s += kLuma[c] * (f[3 * x + c] + eps);
            for (int c = 0; c < 3; ++c) o[3 * x + c] = kLuma[c] * (f[3 * x + c] + eps) / s;
        }
    }
    return a;
}

cv::Mat toLuma(const cv::Mat &img3, const cv::Mat &weights) {
    cv::Mat out(img3.size(), CV_32FC1);
    for (int y = 0; y < img3.rows; ++y) {
        const float *p = img3.ptr<float>(y), *a = weights.ptr<float>(y);
        float *o = out.ptr<float>(y);
        for (int x = 0; x < img3.cols; ++x) {
            o[x] = a[3 * x] * p[3 * x] + a[3 * x + 1] * p[3 * x + 1] + a[3 * x + 2] * p[3 * x + 2];
        }
    }
    return out;
}

void smooth(cv::Mat &img, double sigma) {
    if (sigma > 0) cv::GaussianBlur(img, img, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
}

// Takes out of `dev` (a deviation, 0 off the support) what varies over more than `broad` px: its
// Gaussian blur over the support, normalised by the blurred support so the edges are not pulled
// towards 0. Linear in `dev`, so it folds into the eigenERI basis like the smoothing.
void removeBroad(cv::Mat &dev, const cv::Mat &support, double broad) {
    if (broad <= 0) return;
    cv::Mat w;
    if (support.channels() > 1) cv::extractChannel(support, w, 0);
    else w = support;
    w.convertTo(w, CV_32F);
    cv::Mat wb;
    cv::GaussianBlur(w, wb, cv::Size(), broad, broad, cv::BORDER_CONSTANT);
    wb = cv::max(wb, 1e-3);
    std::vector<cv::Mat> planes;
    cv::split(dev, planes);
    for (cv::Mat &p : planes) {
        cv::Mat low;
        cv::GaussianBlur(p.mul(w), low, cv::Size(), broad, broad, cv::BORDER_CONSTANT);
        p = p - (low / wb).mul(w);
    }
    cv::merge(planes, dev);
}

Result<void> check(const TransferOptions &o) {
    if (!(o.minRatio > 0 && o.minRatio <= 1 && o.maxRatio >= 1 && o.maxRatio <= 16)) {
        return makeError(ErrorCode::InvalidArgument, "ratio limits must satisfy 0 < min <= 1 <= max <= 16");
    }
    if (!(o.blurSigma >= 0 && o.blurSigma <= 50)) return makeError(ErrorCode::InvalidArgument, "ratio blur sigma out of range (0..50 px)");
    if (!(o.broadSigma >= 0 && o.broadSigma <= 2)) return makeError(ErrorCode::InvalidArgument, "broad shading sigma out of range (0..2 eye distances)");
    if (!(o.eyeMargin >= 0 && o.eyeMargin < 1 && o.mouthMargin >= 0 && o.mouthMargin < 1 &&
          o.holeFeather >= 0 && o.holeFeather < 1 && o.edgeMargin >= 0 && o.edgeMargin < 1 &&
          o.skinLow >= 0 && o.skinHigh >= o.skinLow && o.skinHigh < 1 && o.hairMargin >= 0 && o.hairMargin < 1)) {
        return makeError(ErrorCode::InvalidArgument, "transfer mask margins out of range (0..1 eye distances)");
    }
    if (!(o.textureGain >= 0 && o.textureGain <= 4 && o.gateLow >= 0 && o.gateHigh >= 0 && o.gateHigh <= 10)) {
        return makeError(ErrorCode::InvalidArgument, "texture gain (0..4) or gate (0..10) out of range");
    }
    return {};
}

}  // namespace

cv::Mat transferMask(const texture::FtdModel &model, const TransferOptions &o) {
    if (o.mode == RatioMode::Raw) return model.mask.clone();
    const std::vector<Point> &c = model.neutralControl;
    const double es = texture::controlEyeDistance(c);
    using Id = mpeg4::FeaturePointId;
    auto holes = [&](const std::vector<std::vector<cv::Point>> &polys, double margin) {
        cv::Mat m(model.mask.size(), CV_8UC1, cv::Scalar(0));
        cv::fillPoly(m, polys, cv::Scalar(255), cv::LINE_AA);
        const int grow = static_cast<int>(std::lround(margin * es));
        if (grow > 0) {
            cv::dilate(m, m, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * grow + 1, 2 * grow + 1)));
        }
        return m;
    };
    const cv::Mat eyes = holes({pick(c, {Id{3, 7}, Id{3, 1}, Id{3, 11}, Id{3, 3}}),
                                pick(c, {Id{3, 8}, Id{3, 2}, Id{3, 12}, Id{3, 4}})},
                               o.eyeMargin);
    const cv::Mat mouth = holes({pick(c, {Id{8, 3}, Id{2, 2}, Id{8, 4}, Id{2, 3}})}, o.mouthMargin);
    cv::Mat h, keep;
    cv::bitwise_or(eyes, mouth, h);
    h.convertTo(keep, CV_32F, -1.0 / 255, 1.0);  // 1 - hole
    if (o.holeFeather > 0) {
        // Feathered outwards from the grown hole, so the hole itself stays at 0.
        const double sigma = o.holeFeather * es;
        cv::GaussianBlur(keep, keep, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
        keep.setTo(0, h > 127);
    }
    cv::Mat out = model.mask.mul(keep);
    if (o.edgeMargin > 0) {
        // The distance to the outline of the model's mask (its support), eased into a 0-1 ramp.
        cv::Mat dist;
        const cv::Mat filledHoles = (model.mask > 0) | (h > 127);  // the holes are not the outline
        cv::distanceTransform(filledHoles, dist, cv::DIST_L2, 3);
        const float ramp = static_cast<float>(o.edgeMargin * es);
        for (int y = 0; y < dist.rows; ++y) {
            const float *d = dist.ptr<float>(y);
            float *m = out.ptr<float>(y);
            for (int x = 0; x < dist.cols; ++x) {
                const float t = std::min(1.0f, d[x] / ramp);
                m[x] *= t * t * (3 - 2 * t);
            }
        }
    }
    if (o.skinHigh > 0) {
        // Luminance of the performer's neutral against its median over the face (a robust skin
        // level), eased from skinLow to skinHigh, lightly blurred so strands leave no speckle.
        cv::Mat grey, f;
        cv::cvtColor(model.neutralCrop, grey, cv::COLOR_BGR2GRAY);
        grey.convertTo(f, CV_32F);
        std::vector<float> values;
        for (int i = 0; i < static_cast<int>(f.total()); ++i) {
            if (out.ptr<float>()[i] > 0.5f) values.push_back(f.ptr<float>()[i]);
        }
        if (!values.empty()) {
            std::nth_element(values.begin(), values.begin() + static_cast<long>(values.size() / 2), values.end());
            const float median = std::max(1.0f, values[values.size() / 2]);
            const float lo = static_cast<float>(o.skinLow), span = static_cast<float>(std::max(1e-3, o.skinHigh - o.skinLow));
            cv::Mat w(f.size(), CV_32FC1);
            for (int i = 0; i < static_cast<int>(f.total()); ++i) {
                const float t = std::clamp((f.ptr<float>()[i] / median - lo) / span, 0.0f, 1.0f);
                w.ptr<float>()[i] = t * t * (3 - 2 * t);
            }
            const int grow = static_cast<int>(std::lround(o.hairMargin * es));
            if (grow > 0) {
                // The grown hair (the weight's erosion) over the brows, eased in over 0.1 eye
                // distances up from the brows' top: the brows themselves are not hair.
                cv::Mat grown;
                cv::erode(w, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * grow + 1, 2 * grow + 1)));
                double browTop = 1e9;
                for (auto id : {Id{4, 1}, Id{4, 2}, Id{4, 3}, Id{4, 4}, Id{4, 5}, Id{4, 6}}) {
                    browTop = std::min(browTop, c[*mpeg4::productIndex(id)].y);
                }
                const double ease = 0.1 * es;
                for (int y = 0; y < w.rows; ++y) {
                    const float t = static_cast<float>(std::clamp((browTop - y) / ease, 0.0, 1.0));
                    const float band = t * t * (3 - 2 * t);
                    float *wy = w.ptr<float>(y);
                    const float *gy = grown.ptr<float>(y);
                    for (int x = 0; x < w.cols; ++x) wy[x] += band * (gy[x] - wy[x]);
                }
            }
            const double sigma = 0.02 * es;
            if (sigma > 0.3) cv::GaussianBlur(w, w, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
            out = out.mul(w);
        }
    }
    return out;
}

Result<RatioTransfer> RatioTransfer::create(const texture::FtdModel &model, const TransferOptions &o) {
    if (auto r = check(o); !r) return r.error();
    const texture::EriLayout &layout = model.eriLayout();
    const int modelCh = layout.channels();
    RatioTransfer t;
    t.options_ = o;
    t.channels_ = (o.mode == RatioMode::Luma || modelCh == 1) ? 1 : 3;
    t.size_ = layout.size();
    cv::resize(transferMask(model, o), t.mask_, t.size_, 0, 0, cv::INTER_AREA);
    const int ch = t.channels_;
    for (int i = 0; i < t.size_.area(); ++i) {
        const float m = t.mask_.ptr<float>()[i];
        if (m > 1e-4f) {
            t.pixels_.push_back(i);
            t.weight_.push_back(m);
        }
    }
    if (t.pixels_.empty()) return makeError(ErrorCode::Degenerate, "the transfer mask is empty (margins too wide?)");
    // The gate's regions, feathered as the localised model's are by default.
    const std::vector<cv::Mat> regions = texture::regionMasks(
        model.neutralControl, model.layout.size, t.size_,
        texture::kRegionFeather * texture::controlEyeDistance(model.neutralControl));
    t.regionWeight_.resize(t.pixels_.size());
    for (std::size_t i = 0; i < t.pixels_.size(); ++i) {
        for (std::size_t r = 0; r < kTextureRegions; ++r) {
            t.regionWeight_[i][r] = regions[r].ptr<float>()[t.pixels_[i]];
        }
    }
    const cv::Mat neutral = layout.prepare(model.neutralCrop);
    const cv::Mat weights = (ch == 1 && modelCh == 3) ? lumaWeights(neutral, model.eri.epsilon) : cv::Mat();
    const int k = model.pca.components();
    const std::size_t n = t.pixels_.size();
    t.mean_.resize(static_cast<Eigen::Index>(n * ch));
    t.basis_.resize(static_cast<Eigen::Index>(n * ch), k);
    const Eigen::VectorXf zeros = Eigen::VectorXf::Zero(model.pca.mean.size());
    const cv::Mat outside = layout.toImage(zeros.data());  // 0 on the ERI support, 1 elsewhere
    const double sigma = o.blurSigma * model.eri.scale;
    const double broad = o.broadSigma * texture::controlEyeDistance(model.neutralControl) * model.eri.scale;
    cv::Mat support = cv::Scalar::all(1) - outside;
    for (int j = -1; j < k; ++j) {
        // The deviation from 1 of the mean (j = -1) or the change per unit of component j,
        // zero off the ERI support.
        const float *vec = j < 0 ? model.pca.mean.data() : model.pca.basis.col(j).data();
        cv::Mat img = layout.toImage(vec) - outside;
        if (j < 0) img = img - cv::Scalar::all(1) + outside;  // mean - 1 on the support, 0 off it
        if (!weights.empty()) img = toLuma(img, weights);
        smooth(img, sigma);
        removeBroad(img, support, broad);
        const float *p = img.ptr<float>();
        for (std::size_t i = 0; i < n; ++i) {
            for (int c = 0; c < ch; ++c) {
                const float v = p[static_cast<std::size_t>(t.pixels_[i]) * ch + c];
                const auto row = static_cast<Eigen::Index>(i * ch + c);
                if (j < 0) t.mean_[row] = v;
                else t.basis_(row, j) = v;
            }
        }
    }
    t.gainMean_ = Eigen::VectorXf::Zero(ch);
    t.gainBasis_ = Eigen::MatrixXf::Zero(ch, k);
    if (o.normaliseGain) {
        double total = 0;
        for (float w : t.weight_) total += w;
        for (std::size_t i = 0; i < n; ++i) {
            const float w = static_cast<float>(t.weight_[i] / total);
            for (int c = 0; c < ch; ++c) {
                const auto row = static_cast<Eigen::Index>(i * ch + c);
                t.gainMean_[c] += w * t.mean_[row];
                t.gainBasis_.row(c) += w * t.basis_.row(row);
            }
        }
    }
    if (o.restIsOne) {
        mpeg4::FapVector rest{};
        Eigen::VectorXf c0(k), r0;
        model.predictCoefficients(rest, c0.data());
        t.unmasked(c0, r0);
        // Bounded before inverting: a rest ratio near 0 would blow every frame up.
        t.restInverse_ = r0.unaryExpr([&](float v) {
            return 1.0f / std::clamp(v, static_cast<float>(o.minRatio), static_cast<float>(o.maxRatio));
        });
    }
    return t;
}

void RatioTransfer::unmasked(const Eigen::Ref<const Eigen::VectorXf> &c, Eigen::VectorXf &out) const {
    out = mean_ + basis_ * c;
    for (int ch = 0; ch < channels_; ++ch) {
        const float gain = 1.0f / (1.0f + gainMean_[ch] + gainBasis_.row(ch).dot(c));
        for (Eigen::Index row = ch; row < out.size(); row += channels_) out[row] = (1.0f + out[row]) * gain;
    }
}

namespace {

// FAP i's displacement in eye distances (its FAPU over the eye separation).
double eyeDistances(const mpeg4::FapVector &f, const mpeg4::Fapus &u, std::size_t i) {
    return f[i] * u.of(mpeg4::kProductFapGeometry[i].unit) / (u.es * 1024);
}

// The energy of MPEG-4 group `group` on expressionEnergy()'s scale: its FAPs' mean squared
// displacement in eye distances times the number of FAPs.
double groupEnergy(const mpeg4::FapVector &f, const mpeg4::Fapus &u, int group) {
    double sum = 0;
    int count = 0;
    for (std::size_t i = 0; i < mpeg4::kProductFapCount; ++i) {
        if (mpeg4::kProductFps[mpeg4::kProductFapGeometry[i].fpIndex].group != group) continue;
        const double d = eyeDistances(f, u, i);
        sum += d * d;
        ++count;
    }
    return count ? sum * static_cast<double>(mpeg4::kProductFapCount) / count : 0.0;
}

}  // namespace

double expressionEnergy(const mpeg4::FapVector &f, const mpeg4::Fapus &u) {
    double s = 0;
    for (std::size_t i = 0; i < mpeg4::kProductFapCount; ++i) {
        const double d = eyeDistances(f, u, i);
        s += d * d;
    }
    return s;
}

double textureStrength(const TransferOptions &o, double e) {
    double g = 1.0;
    if (o.gateHigh > o.gateLow) {
        const double t = std::clamp((e - o.gateLow) / (o.gateHigh - o.gateLow), 0.0, 1.0);
        g = t * t * (3 - 2 * t);
    }
    return o.textureGain * g;
}

std::array<double, kTextureRegions> regionExpressionEnergy(const mpeg4::FapVector &f,
                                                           const mpeg4::Fapus &u) {
    const double face = expressionEnergy(f, u);
    const double brows = groupEnergy(f, u, 4), lids = groupEnergy(f, u, 3);
    // forehead, eyes, cheeks, mouth (see the header)
    return {std::max(face, brows), std::max({face, brows, lids}), face, face};
}

RegionStrengths textureStrengths(const TransferOptions &o, const mpeg4::FapVector &faps,
                                 const mpeg4::Fapus &fapus) {
    RegionStrengths s{};
    if (!o.gatePerRegion) {
        s.fill(static_cast<float>(textureStrength(o, expressionEnergy(faps, fapus))));
        return s;
    }
    const auto e = regionExpressionEnergy(faps, fapus);
    for (std::size_t r = 0; r < kTextureRegions; ++r)
        s[r] = static_cast<float>(textureStrength(o, e[r]));
    return s;
}

void RatioTransfer::ratio(const float *coefficients, cv::Mat &out, float strength) const {
    RegionStrengths all;
    all.fill(strength);
    ratio(coefficients, out, all);
}

void RatioTransfer::ratio(const float *coefficients, cv::Mat &out,
                          const RegionStrengths &strengths) const {
    out.create(size_, CV_32FC(channels_));
    out.setTo(cv::Scalar::all(1.0));
    const int k = components();
    const Eigen::Map<const Eigen::VectorXf> c(coefficients, k);
    float gain[3] = {1, 1, 1};
    for (int ch = 0; ch < channels_; ++ch) gain[ch] = 1.0f / (1.0f + gainMean_[ch] + gainBasis_.row(ch).dot(c));
    const float lo = static_cast<float>(options_.minRatio), hi = static_cast<float>(options_.maxRatio);
    const bool rest = restInverse_.size() > 0;
    float *o = out.ptr<float>();
    for (std::size_t i = 0; i < pixels_.size(); ++i) {
        const float m = weight_[i];
        float strength = 0;
        for (std::size_t r = 0; r < kTextureRegions; ++r)
            strength += regionWeight_[i][r] * strengths[r];
        for (int ch = 0; ch < channels_; ++ch) {
            const auto row = static_cast<Eigen::Index>(i * channels_ + ch);
            const float v = mean_[row] + basis_.row(row).dot(c);
            const float ratio = (1.0f + v) * gain[ch] * (rest ? restInverse_[row] : 1.0f);
            const float r = 1.0f + strength * m * (ratio - 1.0f);
            o[static_cast<std::size_t>(pixels_[i]) * channels_ + ch] = std::clamp(r, lo, hi);
        }
    }
}

cv::Mat conditionRatio(const cv::Mat &raw, const cv::Mat &neutral, const cv::Mat &support,
                       const cv::Mat &mask, const TransferOptions &o, double sigma, double epsilon,
                       double broad) {
    cv::Mat rho;
    if (o.mode == RatioMode::Luma && raw.channels() == 3) rho = toLuma(raw, lumaWeights(neutral, epsilon));
    else rho = raw.clone();
    const int ch = rho.channels();
    cv::Mat dev = rho - cv::Scalar::all(1);
    {
        cv::Mat s;
        if (ch == 3) cv::cvtColor(support, s, cv::COLOR_GRAY2BGR);
        else s = support;
        dev = dev.mul(s);
    }
    smooth(dev, sigma);
    removeBroad(dev, support, broad);
    float gain[3] = {1, 1, 1};
    if (o.normaliseGain) {
        const double total = cv::sum(mask)[0];
        for (int c = 0; c < ch; ++c) {
            cv::Mat plane;
            cv::extractChannel(dev, plane, c);
            gain[c] = static_cast<float>(1.0 / (1.0 + plane.dot(mask) / total));
        }
    }
    cv::Mat out(dev.size(), CV_32FC(ch));
    const float lo = static_cast<float>(o.minRatio), hi = static_cast<float>(o.maxRatio);
    for (int y = 0; y < dev.rows; ++y) {
        const float *d = dev.ptr<float>(y), *m = mask.ptr<float>(y);
        float *r = out.ptr<float>(y);
        for (int x = 0; x < dev.cols; ++x) {
            for (int c = 0; c < ch; ++c) {
                r[x * ch + c] = std::clamp(1.0f + m[x] * ((1.0f + d[x * ch + c]) * gain[c] - 1.0f), lo, hi);
            }
        }
    }
    return out;
}

}  // namespace ftd::synth
