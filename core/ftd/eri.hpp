#pragma once
// Expression ratio images: R(u,v) = F_i(u,v) / F_0(u,v), both frames warped into the neutral
// geometry of the model crop, kept only inside the face mask, as vectors for the PCA.
//
// The ratio is computed at a reduced resolution (EriLayout::scale of the crop): ratio images
// are smooth by nature (the literature blurs them against alignment noise anyway), and a
// quarter of the pixels makes the PCA, the model and the per-frame reconstruction 4x cheaper.
// Colour (a ratio per channel) is the default: held-out self-reenactment (ftd-eval, block
// protocol) measured it better than a luminance ratio by 1.0 dB FTD PSNR on d3 (30.6 vs 29.6)
// and 0.7 dB on d18 (37.1 vs 36.5), oracle 0.9-1.2 dB; a luminance ratio can always be derived
// from a colour one at synthesis time, where cross-identity transfer may prefer it.
//
// Thread-safety: EriLayout is immutable after construction; its calls may run concurrently.

#include <vector>

#include <opencv2/core.hpp>

namespace ftd::texture {

struct EriOptions {
    bool colour = true;          // a ratio per BGR channel (else one luminance ratio)
    double scale = 0.5;          // ERI resolution as a fraction of the crop
    double epsilon = 5.0 / 255;  // added to numerator and denominator: guards tiny F_0
    double minRatio = 0.25;      // clamp (FINDINGS.md: touches under 1% of face pixels)
    double maxRatio = 4.0;
};

class EriLayout {
public:
    // `mask` is the crop's feathered face mask (CV_32FC1, crop size). Pixels whose mask at the
    // ERI resolution exceeds `threshold` are the vector's entries.
    EriLayout(const cv::Mat &mask, const EriOptions &options, float threshold = 0.02f);

    int channels() const { return options_.colour ? 3 : 1; }
    int dims() const { return static_cast<int>(pixels_.size()) * channels(); }
    cv::Size size() const { return size_; }          // ERI resolution
    cv::Size cropSize() const { return cropSize_; }
    const EriOptions &options() const { return options_; }
    const cv::Mat &mask() const { return mask_; }    // at ERI resolution, CV_32FC1
    // The pixels (offsets into the ERI image) of the vector's entries: entry i * channels() + c
    // is channel c of pixel pixels()[i].
    const std::vector<int> &pixels() const { return pixels_; }

    // The ratio of two crops (CV_8UC3, crop size) into out[dims()].
    void ratio(const cv::Mat &frameCrop, const cv::Mat &neutralCrop, float *out) const;

    // A crop (CV_8UC3, crop size) at ERI resolution in [0,1] floats, channels() channels.
    cv::Mat prepare(const cv::Mat &crop) const;

    // The ratio image at ERI resolution (CV_32FC3 or CV_32FC1) from a vector; 1 outside the mask.
    cv::Mat toImage(const float *vec) const;

    // The ratio image at crop resolution, blended to 1 by the feathered mask.
    cv::Mat toCropImage(const float *vec, const cv::Mat &cropMask) const;

private:
    EriOptions options_;
    cv::Size cropSize_, size_;
    cv::Mat mask_;
    std::vector<int> pixels_;  // offsets into the ERI image
};

}  // namespace ftd::texture
