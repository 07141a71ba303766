#include "core/ftd/eri.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace ftd::texture {

EriLayout::EriLayout(const cv::Mat &mask, const EriOptions &options, float threshold)
    : options_(options), cropSize_(mask.size()) {
    size_ = cv::Size(std::max(1, static_cast<int>(std::lround(cropSize_.width * options.scale))),
                     std::max(1, static_cast<int>(std::lround(cropSize_.height * options.scale))));
    cv::resize(mask, mask_, size_, 0, 0, cv::INTER_AREA);
    for (int i = 0; i < size_.area(); ++i) {
        if (mask_.ptr<float>()[i] > threshold) pixels_.push_back(i);
    }
}

cv::Mat EriLayout::prepare(const cv::Mat &crop) const {
    cv::Mat small, f;
    cv::resize(crop, small, size_, 0, 0, cv::INTER_AREA);
    if (!options_.colour && small.channels() == 3) cv::cvtColor(small, small, cv::COLOR_BGR2GRAY);
    small.convertTo(f, CV_32F, 1.0 / 255);
    return f;
}

void EriLayout::ratio(const cv::Mat &frameCrop, const cv::Mat &neutralCrop, float *out) const {
    const cv::Mat a = prepare(frameCrop), b = prepare(neutralCrop);
    const int ch = channels();
    const float eps = static_cast<float>(options_.epsilon);
    const float lo = static_cast<float>(options_.minRatio), hi = static_cast<float>(options_.maxRatio);
    const float *pa = a.ptr<float>(), *pb = b.ptr<float>();
    for (std::size_t i = 0; i < pixels_.size(); ++i) {
        const int o = pixels_[i] * ch;
        for (int c = 0; c < ch; ++c) {
            out[i * ch + c] = std::clamp((pa[o + c] + eps) / (pb[o + c] + eps), lo, hi);
        }
    }
}

cv::Mat EriLayout::toImage(const float *vec) const {
    const int ch = channels();
    cv::Mat img(size_, CV_32FC(ch), cv::Scalar::all(1.0));
    float *p = img.ptr<float>();
    for (std::size_t i = 0; i < pixels_.size(); ++i) {
        for (int c = 0; c < ch; ++c) p[pixels_[i] * ch + c] = vec[i * ch + c];
    }
    return img;
}

cv::Mat EriLayout::toCropImage(const float *vec, const cv::Mat &cropMask) const {
    cv::Mat small = toImage(vec), big;
    cv::resize(small, big, cropSize_, 0, 0, cv::INTER_LINEAR);
    // R = 1 + mask (R - 1): the feather fades the ratio out instead of cutting it.
    const int ch = channels();
    float *p = big.ptr<float>();
    const float *m = cropMask.ptr<float>();
    for (int i = 0; i < cropSize_.area(); ++i) {
        for (int c = 0; c < ch; ++c) p[i * ch + c] = 1.0f + m[i] * (p[i * ch + c] - 1.0f);
    }
    return big;
}

}  // namespace ftd::texture
