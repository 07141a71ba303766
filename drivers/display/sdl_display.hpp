#pragma once
// SdlDisplay: the avatar on the kiosk's own screen (output.display), through SDL2: KMS/DRM on a
// board with no desktop, X11 or Wayland on one with a desktop, or SDL's offscreen driver in the
// tests. It shows what composeScreen() (screen_layout.hpp) makes of the latest frame handed to
// it: the avatar letter-boxed full-screen, an optional camera inset and a banner line.
//
// One thread of its own owns every SDL call (SDL wants the window's events pumped by the thread
// that made it): show() only hands the frame over, so the pipeline never waits for the screen's
// vertical sync, and a screen slower than the camera shows the newest frame (older ones are
// skipped, not queued). Keys and mouse are ignored (a kiosk has none; a quit request from a
// desktop's window manager is ignored too: the daemon is stopped by its service).
//
// Requires: at most one SdlDisplay in a process at a time (SDL's video subsystem is global).
// Ownership: show() copies what it is given. Thread-safety: show(), presented(), readBack() and
// screenSize() from any thread; open() and the destructor from one.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "drivers/display/screen_layout.hpp"

namespace ftd::drivers {

struct DisplaySettings {
    // SDL's video driver: "" lets SDL choose (SDL_VIDEODRIVER, else the first that works:
    // x11, wayland, KMSDRM, ...); "kmsdrm", "x11", "wayland", "offscreen".
    std::string driver;
    // A window of this size; 0x0: full screen at the display's own resolution.
    cv::Size size{0, 0};
    ScreenLayoutOptions layout;
};

class SdlDisplay {
  public:
    // Opens the screen and starts the display thread. IoError naming the driver and SDL's own
    // reason when no screen can be opened (no display, no permission on /dev/dri, ...), within
    // a few seconds.
    static Result<std::unique_ptr<SdlDisplay>> open(const DisplaySettings &settings);
    ~SdlDisplay();  // closes the window and ends the thread
    SdlDisplay(const SdlDisplay &) = delete;
    SdlDisplay &operator=(const SdlDisplay &) = delete;

    // The next picture to show. `avatar` required (BGR or grey); `camera` may be empty; an empty
    // `banner` shows none.
    void show(const cv::Mat &avatar, const cv::Mat &camera, const std::string &banner);
    // Pictures put on the screen so far.
    std::uint64_t presented() const;
    // What the screen shows now, read back from SDL's renderer (BGR, the screen's size); empty
    // when nothing was shown within `timeout`. For tests and diagnostics: it costs a copy.
    cv::Mat readBack(std::chrono::milliseconds timeout);
    cv::Size screenSize() const;
    const std::string &driverName() const;  // the driver SDL really uses

  private:
    struct State;
    explicit SdlDisplay(std::unique_ptr<State> state);
    std::unique_ptr<State> state_;
};

}  // namespace ftd::drivers
