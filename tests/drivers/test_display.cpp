// The kiosk screen: the layout's geometry checked by hand, and the SDL display on SDL's
// offscreen driver (no screen needed): what it reads back is what was shown.
#include <chrono>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "drivers/display/screen_layout.hpp"
#include "drivers/display/sdl_display.hpp"

using namespace ftd;
using namespace ftd::drivers;

namespace {

// A picture whose every pixel says where it is: left half red, right half blue (BGR).
cv::Mat halves(cv::Size size) {
    cv::Mat m(size, CV_8UC3, cv::Scalar(0, 0, 255));
    m(cv::Rect(size.width / 2, 0, size.width - size.width / 2, size.height)).setTo(cv::Scalar(255, 0, 0));
    return m;
}

TEST(ScreenLayout, LetterboxKeepsTheAspectAndCentres) {
    // 200x100 on 400x400: scaled x2 to 400x200, 100 px bars above and below.
    EXPECT_EQ(letterbox({200, 100}, {400, 400}), cv::Rect(0, 100, 400, 200));
    // 300x400 (a portrait) on 800x480: x1.2 to 360x480, 220 px bars left and right.
    EXPECT_EQ(letterbox({300, 400}, {800, 480}), cv::Rect(220, 0, 360, 480));
    EXPECT_EQ(letterbox({640, 480}, {640, 480}), cv::Rect(0, 0, 640, 480));
}

TEST(ScreenLayout, TheAvatarFillsItsBoxAndTheBarsAreBlack) {
    ScreenLayoutOptions o;
    o.banner = false;
    const cv::Mat s = composeScreen(halves({200, 100}), cv::Mat(), "", {400, 400}, o);
    ASSERT_EQ(s.size(), cv::Size(400, 400));
    EXPECT_EQ(s.at<cv::Vec3b>(50, 200), cv::Vec3b(0, 0, 0));     // top bar
    EXPECT_EQ(s.at<cv::Vec3b>(350, 200), cv::Vec3b(0, 0, 0));    // bottom bar
    EXPECT_EQ(s.at<cv::Vec3b>(200, 100), cv::Vec3b(0, 0, 255));  // left half: red
    EXPECT_EQ(s.at<cv::Vec3b>(200, 300), cv::Vec3b(255, 0, 0));  // right half: blue
}

TEST(ScreenLayout, InsetInTheCornerAndABannerAtTheBottom) {
    ScreenLayoutOptions o;
    o.inset = true;
    o.insetFraction = 0.25;
    const cv::Mat camera(120, 160, CV_8UC3, cv::Scalar(0, 255, 0));
    const cv::Mat s = composeScreen(cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90)), camera,
                                    "Look at the camera", {640, 480}, o);
    // The inset: 160x120 in a 160x120 box, 6 px from the bottom-right corner.
    EXPECT_EQ(s.at<cv::Vec3b>(480 - 6 - 60, 640 - 6 - 80), cv::Vec3b(0, 255, 0));
    EXPECT_EQ(s.at<cv::Vec3b>(100, 100), cv::Vec3b(90, 90, 90));
    // The banner darkens the bottom strip and writes white text in it.
    cv::Mat strip;
    cv::cvtColor(s(cv::Rect(0, 455, 400, 25)), strip, cv::COLOR_BGR2GRAY);
    double lo = 0, hi = 0;
    cv::minMaxLoc(strip, &lo, &hi);
    EXPECT_LT(lo, 40);
    EXPECT_GT(hi, 200);
    // Without a camera or a text, neither.
    const cv::Mat plain = composeScreen(cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90)), cv::Mat(), "",
                                        {640, 480}, o);
    EXPECT_EQ(cv::countNonZero(plain.reshape(1) != 90), 0);
}

TEST(SdlDisplay, ShowsTheAvatarOnTheOffscreenDriver) {
    DisplaySettings s;
    s.driver = "offscreen";
    s.size = {320, 240};
    s.layout.banner = false;
    auto d = SdlDisplay::open(s);
    ASSERT_TRUE(d) << d.error().message;
    EXPECT_EQ((*d)->driverName(), "offscreen");
    EXPECT_EQ((*d)->screenSize(), cv::Size(320, 240));
    (*d)->show(halves({160, 240}), cv::Mat(), "");
    const cv::Mat back = (*d)->readBack(std::chrono::seconds(5));
    ASSERT_EQ(back.size(), cv::Size(320, 240));
    // 160x240 letter-boxed to 320x240: 80 px black either side, red then blue between.
    EXPECT_EQ(back.at<cv::Vec3b>(120, 40), cv::Vec3b(0, 0, 0));
    EXPECT_EQ(back.at<cv::Vec3b>(120, 120), cv::Vec3b(0, 0, 255));
    EXPECT_EQ(back.at<cv::Vec3b>(120, 200), cv::Vec3b(255, 0, 0));
    EXPECT_EQ(back.at<cv::Vec3b>(120, 280), cv::Vec3b(0, 0, 0));
    EXPECT_GE((*d)->presented(), 1u);
    // A fast producer is not held up by the screen: show() returns at once, frames are skipped.
    const auto t = std::chrono::steady_clock::now();
    for (int i = 0; i < 200; ++i) (*d)->show(halves({160, 240}), cv::Mat(), "");
    EXPECT_LT(std::chrono::steady_clock::now() - t, std::chrono::seconds(2));
}

TEST(SdlDisplay, ANameThatIsNoDriverIsAClearError) {
    DisplaySettings s;
    s.driver = "no-such-driver";
    auto d = SdlDisplay::open(s);
    ASSERT_FALSE(d);
    EXPECT_NE(d.error().message.find("output.display: cannot open the screen (video driver 'no-such-driver')"),
              std::string::npos)
        << d.error().message;
}

}  // namespace
