#include "core/face/linear_resample.hpp"

#include <cmath>

namespace ftd::face {

namespace {
constexpr int kCoefScale = 1 << 11;  // OpenCV's INTER_RESIZE_COEF_SCALE
}  // namespace

void LinearResample::assign(const cv::Mat &src, double s) {
    CV_Assert(src.type() == CV_8UC1 && !src.empty() && s > 0);
    // cv::resize with a factor and no size: the size rounded from the factor, and the inverse
    // scale used for the offsets is 1 / factor (not the ratio of the rounded sizes).
    const int dw = cv::saturate_cast<int>(src.cols * s), dh = cv::saturate_cast<int>(src.rows * s);
    CV_Assert(dw > 0 && dh > 0);
    src_ = src;
    // A factor that rounds to the same size is a copy in cv::resize (whatever the factor):
    // weights (1, 0) on the pixel itself give exactly that.
    const bool copy = dw == src.cols && dh == src.rows;
    const double scale = copy ? 1.0 : 1.0 / s;
    xofs_.resize(static_cast<std::size_t>(dw));
    alpha_.resize(2 * static_cast<std::size_t>(dw));
    for (int dx = 0; dx < dw; ++dx) {
        float fx = static_cast<float>((dx + 0.5) * scale - 0.5);
        int sx = cvFloor(fx);
        fx -= static_cast<float>(sx);
        if (sx < 0) fx = 0, sx = 0;
        if (sx >= src.cols - 1) fx = 0, sx = src.cols - 1;
        const auto i = static_cast<std::size_t>(dx);
        xofs_[i] = sx;
        alpha_[2 * i] = cv::saturate_cast<std::int16_t>((1.f - fx) * kCoefScale);
        alpha_[2 * i + 1] = cv::saturate_cast<std::int16_t>(fx * kCoefScale);
    }
    yofs_.resize(static_cast<std::size_t>(dh));
    beta_.resize(2 * static_cast<std::size_t>(dh));
    for (int dy = 0; dy < dh; ++dy) {
        // Rows are not clamped here: OpenCV clamps the row indices only, so above the first row
        // both weights fall on row 0 (and their sum need not be exactly one).
        float fy = static_cast<float>((dy + 0.5) * scale - 0.5);
        const int sy = cvFloor(fy);
        fy -= static_cast<float>(sy);
        const auto i = static_cast<std::size_t>(dy);
        yofs_[i] = sy;
        beta_[2 * i] = cv::saturate_cast<std::int16_t>((1.f - fy) * kCoefScale);
        beta_[2 * i + 1] = cv::saturate_cast<std::int16_t>(fy * kCoefScale);
    }
}

cv::Mat LinearResample::image() const {
    cv::Mat out(size(), CV_8UC1);
    for (int y = 0; y < rows(); ++y) {
        std::uint8_t *o = out.ptr<std::uint8_t>(y);
        for (int x = 0; x < cols(); ++x) o[x] = at(x, y);
    }
    return out;
}

}  // namespace ftd::face
