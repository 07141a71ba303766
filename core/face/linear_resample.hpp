#pragma once
// Single pixels of an 8-bit grey image scaled by cv::resize(src, dst, cv::Size(), s, s,
// cv::INTER_LINEAR), computed on demand instead of resampling the whole picture.
//
// Why: the tracker fits dlib's shape predictor on a crop scaled up so that the face is 400 px
// wide (sub-pixel landmarks), a 680x680 picture for a 150 px face, of which the predictor reads
// only its feature pixels (400 per cascade, 4000 per fit): resampling the whole crop was a
// seventh of the tracker's CPU. Each pixel here is OpenCV 4's own fixed-point bilinear value
// (11-bit weights from float offsets, rounded as OpenCV rounds them, the same shifts), so the
// picture is cv::resize's to the bit (tests/face/test_linear_resample.cpp compares every pixel).
//
// Thread-safety: at() and image() only read (but for assign()); it holds a view of `src`, which must outlive
// it and not change.

#include <algorithm>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace ftd::face {

class LinearResample {
public:
    // Requires `src` CV_8UC1 with at least one pixel and s > 0 such that the size below is not
    // empty. The scaled picture's size is cv::resize's for the factor: cvRound(cols * s) x
    // cvRound(rows * s) (saturate_cast of the products, as cv::resize computes it).
    LinearResample(const cv::Mat &src, double s) { assign(src, s); }
    LinearResample() = default;  // an empty picture until assign()
    // The same for another picture or factor, reusing the tables' memory (a fit a frame
    // allocates nothing).
    void assign(const cv::Mat &src, double s);

    int cols() const { return static_cast<int>(xofs_.size()); }
    int rows() const { return static_cast<int>(yofs_.size()); }
    cv::Size size() const { return {cols(), rows()}; }

    // Pixel (x, y) of the scaled picture; requires 0 <= x < cols(), 0 <= y < rows().
    std::uint8_t at(int x, int y) const {
        const int sy = yofs_[static_cast<std::size_t>(y)];
        const int r0 = std::clamp(sy, 0, src_.rows - 1), r1 = std::clamp(sy + 1, 0, src_.rows - 1);
        const int h0 = horizontal(src_.ptr<std::uint8_t>(r0), x), h1 = horizontal(src_.ptr<std::uint8_t>(r1), x);
        const int b0 = beta_[2 * static_cast<std::size_t>(y)], b1 = beta_[2 * static_cast<std::size_t>(y) + 1];
        // OpenCV's VResizeLinear<uchar, int, short, ...>: the product of two 11-bit fixed-point
        // weights, scaled down in these steps (not rounded once), and truncated to 8 bits.
        return static_cast<std::uint8_t>((((b0 * (h0 >> 4)) >> 16) + ((b1 * (h1 >> 4)) >> 16) + 2) >> 2);
    }

    // The whole scaled picture (for tests and callers that need every pixel).
    cv::Mat image() const;

private:
    int horizontal(const std::uint8_t *row, int x) const {
        const auto i = static_cast<std::size_t>(x);
        const int sx = xofs_[i];
        // A column past the last source pixel has weights (1, 0): its right neighbour is not read.
        if (alpha_[2 * i + 1] == 0) return row[sx] * alpha_[2 * i];
        return row[sx] * alpha_[2 * i] + row[sx + 1] * alpha_[2 * i + 1];
    }

    cv::Mat src_;
    std::vector<int> xofs_, yofs_;         // per scaled column and row: the first source one
    std::vector<std::int16_t> alpha_, beta_;  // their two weights, 11-bit fixed point
};

}  // namespace ftd::face
