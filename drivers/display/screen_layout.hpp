#pragma once
// ScreenLayout: what the kiosk's own screen shows, composed as one picture of the screen's size:
// the avatar letter-boxed (scaled to fit, centred, aspect kept, black bars), optionally the
// camera as a small inset in the bottom-right corner, and optionally a one-line banner at the
// bottom telling the visitor what the device is doing ("Look at the camera", ...).
// Pure image arithmetic (no SDL, no threads): the display driver (sdl_display.hpp) shows what
// this returns, and the tests check the geometry exactly.

#include <string>

#include <opencv2/core.hpp>

namespace ftd::drivers {

struct ScreenLayoutOptions {
    bool inset = false;          // the camera in a corner
    double insetFraction = 0.25; // the inset's width as a fraction of the screen's width
    bool banner = true;          // the banner line, when there is a text
};

// Where a picture of `picture` size lands when letter-boxed into `screen`: the largest rectangle
// of the picture's aspect that fits, centred (rounded to whole pixels).
// Requires: both sizes positive.
cv::Rect letterbox(cv::Size picture, cv::Size screen);

// The screen: BGR, `screen` size. `avatar` BGR or grey (required, not empty); `camera` BGR or
// grey or empty (no inset then); `banner` empty for none.
cv::Mat composeScreen(const cv::Mat &avatar, const cv::Mat &camera, const std::string &banner,
                      cv::Size screen, const ScreenLayoutOptions &options);

}  // namespace ftd::drivers
