// LinearResample against cv::resize itself: every pixel, on random pictures (every grey level
// next to every other), views into larger images, and the factors the tracker uses.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/face/linear_resample.hpp"

using namespace ftd;

namespace {
// Every pixel of LinearResample(src, s) equals cv::resize(src, s, INTER_LINEAR)'s.
void expectResizesExactly(const cv::Mat &src, double s) {
    cv::Mat ref;
    cv::resize(src, ref, cv::Size(), s, s, cv::INTER_LINEAR);
    const face::LinearResample lazy(src, s);
    ASSERT_EQ(lazy.size(), ref.size()) << src.size() << " x" << s;
    const cv::Mat ours = lazy.image();
    int differ = 0;
    for (int y = 0; y < ref.rows; ++y) {
        for (int x = 0; x < ref.cols; ++x) differ += ours.at<uchar>(y, x) != ref.at<uchar>(y, x);
    }
    EXPECT_EQ(differ, 0) << src.size() << " x" << s << ": " << differ << " of " << ref.total() << " pixels differ";
}
}  // namespace

TEST(LinearResample, GivesCvResizesPixelsExactly) {
    cv::RNG rng(16);
    const double factors[] = {1.0, 1.013, 1.5, 2.0, 2.7, 400.0 / 147.3, 400.0 / 104.0, 3.9, 0.8};
    for (const cv::Size size : {cv::Size(2, 2), cv::Size(3, 7), cv::Size(61, 57), cv::Size(252, 249)}) {
        cv::Mat src(size, CV_8UC1);
        rng.fill(src, cv::RNG::UNIFORM, 0, 256);
        for (const double s : factors) expectResizesExactly(src, s);
    }
    // Hard edges (0 next to 255), where a rounding step off by one shows.
    cv::Mat bars(40, 40, CV_8UC1);
    for (int y = 0; y < bars.rows; ++y) {
        for (int x = 0; x < bars.cols; ++x) bars.at<uchar>(y, x) = ((x / 3 + y / 2) % 2) ? 255 : 0;
    }
    for (const double s : factors) expectResizesExactly(bars, s);
}

TEST(LinearResample, ReadsAViewInsideALargerImageThroughItsStep) {
    cv::RNG rng(7);
    cv::Mat frame(120, 160, CV_8UC1);
    rng.fill(frame, cv::RNG::UNIFORM, 0, 256);
    expectResizesExactly(frame(cv::Rect(13, 21, 97, 88)), 2.71);
    // The view's own pixels, not the neighbours it has in the frame: the same as the view copied
    // out on its own (at the view's edges cv::resize repeats its border).
    const cv::Mat view = frame(cv::Rect(13, 21, 97, 88)), alone = view.clone();
    EXPECT_EQ(cv::norm(face::LinearResample(view, 2.71).image(), face::LinearResample(alone, 2.71).image(), cv::NORM_INF), 0.0);
}

TEST(LinearResample, HasCvResizesSizeForTheFactor) {
    const cv::Mat src(100, 147, CV_8UC1, cv::Scalar(9));
    const face::LinearResample lazy(src, 400.0 / 147.0);
    // cvRound(147 * 2.721) = 400, cvRound(100 * 2.721) = 272.
    EXPECT_EQ(lazy.size(), cv::Size(400, 272));
    EXPECT_EQ(lazy.at(123, 45), 9);
}
