#pragma once
// ReplaySource: the fake camera. Plays a video file (OpenCV VideoCapture, FFmpeg backend), a
// folder of images (sorted by name, numbers compared by value: 2.png before 10.png) or a single
// image, through the same FrameSource interface as the live cameras.
//
// Two pacings:
//  - as fast as possible (realtime = false, for tests and benchmarks): every nextFrame() returns
//    the next frame; nothing is ever dropped; timestamps are media time (frame k at k / fps);
//  - real time (realtime = true): the clip runs "live" on the injected Clock from the first
//    start(), at its own rate (or the fps asked for). nextFrame() waits on the clock for the next
//    frame; a consumer slower than the clip misses frames, which show as a sequence gap and in
//    Frame::dropped(), as with a camera. Stopping does not pause the clip: after a restart the
//    frame due at that moment comes next. Timestamps are clock times (frame k at start + k / fps).
//
// Sequence numbers count frames of the play from 0 (frame `first` is 0) and keep counting
// through loops. Without loop, nextFrame() returns Disconnected after frame `last` and
// endOfStream() becomes true; configure() rewinds. Frames are BGR24 (or GREY when configured),
// resized when configure() asks for another size; each frame owns its pixels.
// Thread-safety: see FrameSource.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "drivers/camera/clock.hpp"
#include "drivers/camera/frame_source.hpp"

namespace ftd::drivers {

struct ReplayOptions {
    std::string path;             // video file, folder of images, or one image
    bool loop = false;            // start over after the last frame
    bool realtime = false;        // pace by the clock (see above)
    std::int64_t firstFrame = 0;  // index in the clip of the first frame played
    std::int64_t lastFrame = -1;  // index in the clip of the last frame played; -1: the end
    double fps = 0;               // playback rate; 0: the clip's own (25 for images)
    // Frames larger than this (width x height) are refused at configure(), from the container's
    // header (or, when it does not say, the first frame) and from each image's header, before a
    // stream of them is decoded: 40 MP as for a target image. The URI key max_megapixels sets it.
    std::int64_t maxFramePixels = 40'000'000;
};

class ReplaySource final : public FrameSource {
  public:
    // `clock` paces real-time playback (and is unused otherwise); it must not be null.
    ReplaySource(ReplayOptions options, std::shared_ptr<Clock> clock);
    ~ReplaySource() override;
    ReplaySource(const ReplaySource &) = delete;
    ReplaySource &operator=(const ReplaySource &) = delete;

    std::string name() const override;  // "replay:PATH"
    // Opens the clip and rewinds to the first frame. Errors: NotFound (no such file or folder,
    // or a folder without images), ParseError (not a readable video or image), InvalidArgument
    // (first/last out of the clip, frames beyond maxFramePixels, bad config), Unsupported (a pixel format other than BGR24 or
    // GREY). The config's fps, if set, overrides ReplayOptions::fps.
    Result<StreamFormat> configure(const SourceConfig &config) override;
    Result<void> start() override;
    void stop() noexcept override;
    // Besides FrameSource's errors: ParseError for an image of the folder that does not read
    // or has another size (the next call goes on with the following image).
    Result<Frame> nextFrame(std::chrono::milliseconds timeout) override;
    bool endOfStream() const noexcept override;

    // Frames in the clip file (before first/last), -1 when the container does not say; and the
    // clip's own rate. Valid after configure().
    std::int64_t clipFrameCount() const noexcept;
    double clipFps() const noexcept;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace ftd::drivers
