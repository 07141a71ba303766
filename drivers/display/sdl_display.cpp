#include "drivers/display/sdl_display.hpp"

#include <SDL.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace ftd::drivers {

struct SdlDisplay::State {
    DisplaySettings settings;
    std::thread thread;
    mutable std::mutex mutex;
    std::condition_variable changed;
    // Handed over by show(), taken by the display thread.
    cv::Mat avatar, camera;
    std::string banner;
    std::uint64_t submitted = 0, shownSubmission = 0;
    // Set once by the display thread when it has opened the screen (or failed to).
    bool ready = false;
    std::string error;
    std::string driver;
    cv::Size screen;
    std::atomic<std::uint64_t> presented{0};
    // readBack(): a request and its answer.
    bool readRequested = false;
    cv::Mat readResult;
    std::uint64_t readSerial = 0;
    std::atomic<bool> stopping{false};

    void run();
};

namespace {

std::string sdlError(const char *what) {
    const char *e = SDL_GetError();
    return std::string(what) + ": " + (e && *e ? e : "unknown error");
}

}  // namespace

void SdlDisplay::State::run() {
    SDL_Window *window = nullptr;
    SDL_Renderer *renderer = nullptr;
    SDL_Texture *texture = nullptr;
    cv::Size textureSize;
    // SDL keeps the hints set below until SDL_Quit(): quit it all when nothing else in the
    // process uses it (this display is its only user).
    auto quitVideo = [] {
        SDL_QuitSubSystem(SDL_INIT_VIDEO);
        if (SDL_WasInit(SDL_INIT_EVERYTHING) == 0) SDL_Quit();
    };
    auto fail = [&](std::string why) {
        std::lock_guard<std::mutex> lock(mutex);
        error = std::move(why);
        ready = true;
        changed.notify_all();
    };
    SDL_SetHint(SDL_HINT_NO_SIGNAL_HANDLERS, "1");  // SIGINT/SIGTERM belong to the daemon
    SDL_SetHint(SDL_HINT_VIDEO_ALLOW_SCREENSAVER, "0");
    if (!settings.driver.empty()) SDL_SetHint(SDL_HINT_VIDEODRIVER, settings.driver.c_str());
    // The offscreen driver draws into memory: without this SDL would put an OpenGL renderer
    // (Mesa, through EGL) behind the window's surface for nothing.
    if (settings.driver == "offscreen") SDL_SetHint(SDL_HINT_FRAMEBUFFER_ACCELERATION, "0");
    if (SDL_InitSubSystem(SDL_INIT_VIDEO) != 0) {
        fail(sdlError("SDL_Init"));
        quitVideo();
        return;
    }
    const bool fullscreen = settings.size.width <= 0 || settings.size.height <= 0;
    // Full screen: a window on the whole first display from the start. Without a window manager
    // (a bare X server on a kiosk) nothing moves a window that was made smaller and centred, so
    // it would keep its first position when it grows to the screen's size.
    SDL_Rect bounds{SDL_WINDOWPOS_CENTERED, SDL_WINDOWPOS_CENTERED, settings.size.width, settings.size.height};
    if (fullscreen && SDL_GetDisplayBounds(0, &bounds) != 0) bounds = {0, 0, 640, 480};
    window = SDL_CreateWindow("ftd-puppet", bounds.x, bounds.y, bounds.w, bounds.h,
                              fullscreen ? SDL_WINDOW_FULLSCREEN_DESKTOP | SDL_WINDOW_BORDERLESS : 0);
    const bool offscreen = settings.driver == "offscreen";
    if (window) {
        // The offscreen driver has no screen to accelerate: its GL path only loads Mesa.
        if (!offscreen) renderer = SDL_CreateRenderer(window, -1, SDL_RENDERER_ACCELERATED | SDL_RENDERER_PRESENTVSYNC);
        // No GPU driver (a board without one, the offscreen driver): the software renderer.
        if (!renderer) renderer = SDL_CreateRenderer(window, -1, SDL_RENDERER_SOFTWARE);
    }
    if (!window || !renderer) {
        fail(sdlError(window ? "SDL_CreateRenderer" : "SDL_CreateWindow"));
        if (window) SDL_DestroyWindow(window);
        quitVideo();
        return;
    }
    SDL_ShowCursor(SDL_DISABLE);
    int ow = 0, oh = 0;
    SDL_GetRendererOutputSize(renderer, &ow, &oh);
    {
        std::lock_guard<std::mutex> lock(mutex);
        driver = SDL_GetCurrentVideoDriver() ? SDL_GetCurrentVideoDriver() : "";
        screen = cv::Size(ow, oh);
        ready = true;
    }
    changed.notify_all();

    while (!stopping) {
        SDL_Event e;
        while (SDL_PollEvent(&e)) {
            // Resizes and exposures are handled below by asking for the output size each time.
        }
        cv::Mat a, c;
        std::string b;
        bool fresh = false, read = false;
        {
            std::unique_lock<std::mutex> lock(mutex);
            // Woken by a new frame or a read-back; otherwise every 100 ms to pump the events.
            changed.wait_for(lock, std::chrono::milliseconds(100), [&] {
                return stopping || (submitted != shownSubmission && !avatar.empty());
            });
            if (stopping) break;
            fresh = submitted != shownSubmission && !avatar.empty();
            if (fresh) {
                a = avatar;  // shared header: show() replaces, never writes into, these
                c = camera;
                b = banner;
                shownSubmission = submitted;
            }
            read = readRequested;
        }
        SDL_GetRendererOutputSize(renderer, &ow, &oh);
        const cv::Size out(ow, oh);
        if (fresh && ow > 0 && oh > 0) {
            const cv::Mat picture = composeScreen(a, c, b, out, settings.layout);
            if (!texture || textureSize != out) {
                if (texture) SDL_DestroyTexture(texture);
                texture = SDL_CreateTexture(renderer, SDL_PIXELFORMAT_BGR24,
                                            SDL_TEXTUREACCESS_STREAMING, ow, oh);
                textureSize = out;
            }
            if (texture && SDL_UpdateTexture(texture, nullptr, picture.data,
                                             static_cast<int>(picture.step)) == 0) {
                SDL_RenderClear(renderer);
                SDL_RenderCopy(renderer, texture, nullptr, nullptr);
            }
        }
        cv::Mat pixels;
        if (read && fresh) {
            // Read before presenting: after SDL_RenderPresent the back buffer is undefined.
            pixels.create(out, CV_8UC3);
            if (SDL_RenderReadPixels(renderer, nullptr, SDL_PIXELFORMAT_BGR24, pixels.data,
                                     static_cast<int>(pixels.step)) != 0) {
                pixels.release();
            }
        }
        if (fresh) {
            SDL_RenderPresent(renderer);
            ++presented;
            std::lock_guard<std::mutex> lock(mutex);
            screen = out;
        }
        if (read && fresh) {
            // Answered after the present, so a caller of readBack() finds it in presented().
            std::lock_guard<std::mutex> lock(mutex);
            readResult = pixels;
            readRequested = false;
            ++readSerial;
            changed.notify_all();
        }
    }
    if (texture) SDL_DestroyTexture(texture);
    SDL_DestroyRenderer(renderer);
    SDL_DestroyWindow(window);
    quitVideo();
}

Result<std::unique_ptr<SdlDisplay>> SdlDisplay::open(const DisplaySettings &settings) {
    auto state = std::make_unique<State>();
    state->settings = settings;
    State *s = state.get();
    s->thread = std::thread([s] { s->run(); });
    std::unique_lock<std::mutex> lock(s->mutex);
    const bool answered = s->changed.wait_for(lock, std::chrono::seconds(10), [&] { return s->ready; });
    const std::string which = settings.driver.empty() ? "SDL's choice" : "'" + settings.driver + "'";
    if (!answered || !s->error.empty()) {
        const std::string why = answered ? s->error : "no answer from SDL within 10 s";
        s->stopping = true;
        lock.unlock();
        s->changed.notify_all();
        if (answered) {
            s->thread.join();
        } else {
            s->thread.detach();  // stuck inside SDL: leave it rather than hang the caller
            state.release();     // NOLINT: owned by the stuck thread from here on
        }
        return makeError(ErrorCode::IoError,
                         "output.display: cannot open the screen (video driver " + which + "): " + why);
    }
    lock.unlock();
    return std::unique_ptr<SdlDisplay>(new SdlDisplay(std::move(state)));
}

SdlDisplay::SdlDisplay(std::unique_ptr<State> state) : state_(std::move(state)) {}

SdlDisplay::~SdlDisplay() {
    if (!state_) return;
    state_->stopping = true;
    state_->changed.notify_all();
    if (state_->thread.joinable()) state_->thread.join();
}

void SdlDisplay::show(const cv::Mat &avatar, const cv::Mat &camera, const std::string &banner) {
    if (avatar.empty()) return;
    cv::Mat a = avatar.clone(), c = camera.empty() ? cv::Mat() : camera.clone();
    {
        std::lock_guard<std::mutex> lock(state_->mutex);
        state_->avatar = std::move(a);
        state_->camera = std::move(c);
        state_->banner = banner;
        ++state_->submitted;
    }
    state_->changed.notify_all();
}

std::uint64_t SdlDisplay::presented() const { return state_->presented; }

cv::Mat SdlDisplay::readBack(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(state_->mutex);
    const std::uint64_t serial = state_->readSerial;
    state_->readRequested = true;
    // The read happens with the next picture drawn: ask for one by showing the last again.
    ++state_->submitted;
    state_->changed.notify_all();
    if (!state_->changed.wait_for(lock, timeout, [&] { return state_->readSerial != serial; })) {
        state_->readRequested = false;
        return {};
    }
    return state_->readResult;
}

cv::Size SdlDisplay::screenSize() const {
    std::lock_guard<std::mutex> lock(state_->mutex);
    return state_->screen;
}

const std::string &SdlDisplay::driverName() const { return state_->driver; }

}  // namespace ftd::drivers
