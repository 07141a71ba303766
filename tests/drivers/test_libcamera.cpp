// The libcamera source as far as it runs without a camera: format mapping and choice, frame
// duration limits, the one-manager-per-process rule, and clear errors when the camera is absent.
// (Streaming needs a camera: none is attached to the build machines.)
#include <cstdlib>
#include <mutex>
#include <vector>

#include <gtest/gtest.h>

#include "drivers/camera/open_source.hpp"
#include "drivers/libcamera/libcamera_config.hpp"
#include "drivers/libcamera/libcamera_log.hpp"
#include "drivers/libcamera/libcamera_source.hpp"

using namespace ftd;
using namespace ftd::drivers;
using namespace std::chrono_literals;

namespace {

constexpr std::uint32_t fourcc(const char (&s)[5]) {
    return static_cast<std::uint32_t>(s[0]) | (static_cast<std::uint32_t>(s[1]) << 8) |
           (static_cast<std::uint32_t>(s[2]) << 16) | (static_cast<std::uint32_t>(s[3]) << 24);
}

TEST(LibcameraConfig, MapsFormatsByteOrderNotName) {
    EXPECT_EQ(fromLibcameraFourcc(fourcc("RG24")), PixelFormat::Bgr24);  // libcamera RGB888
    EXPECT_EQ(fromLibcameraFourcc(fourcc("XR24")), PixelFormat::Bgrx32);
    EXPECT_EQ(fromLibcameraFourcc(fourcc("R8  ")), PixelFormat::Grey);
    EXPECT_EQ(fromLibcameraFourcc(fourcc("YUYV")), PixelFormat::Yuyv);
    EXPECT_EQ(fromLibcameraFourcc(fourcc("NV12")), PixelFormat::Nv12);
    EXPECT_EQ(fromLibcameraFourcc(fourcc("MJPG")), PixelFormat::Mjpeg);
    EXPECT_FALSE(fromLibcameraFourcc(fourcc("BG24")).has_value());  // libcamera BGR888: R,G,B
    EXPECT_FALSE(fromLibcameraFourcc(fourcc("YU12")).has_value());
    for (PixelFormat p : kAllPixelFormats) EXPECT_EQ(fromLibcameraFourcc(toLibcameraFourcc(p)), p);
}

TEST(LibcameraConfig, ChoosesTheViewfinderFormat) {
    const std::vector<std::uint32_t> rpi = {fourcc("YU12"), fourcc("XR24"), fourcc("NV12"),
                                            fourcc("RG24")};
    SourceConfig c;
    // The camera's proposal when convertible.
    EXPECT_EQ(*chooseLibcameraFormat(rpi, fourcc("NV12"), c), fourcc("NV12"));
    // Else by preference: BGR24 first.
    EXPECT_EQ(*chooseLibcameraFormat(rpi, fourcc("YU12"), c), fourcc("RG24"));
    const std::vector<std::uint32_t> uvc = {fourcc("MJPG"), fourcc("YUYV")};
    EXPECT_EQ(*chooseLibcameraFormat(uvc, fourcc("H264"), c), fourcc("YUYV"));
    // The one requested.
    c.pixelFormat = PixelFormat::Mjpeg;
    EXPECT_EQ(*chooseLibcameraFormat(uvc, fourcc("YUYV"), c), fourcc("MJPG"));
    c.pixelFormat = PixelFormat::Grey;
    auto missing = chooseLibcameraFormat(uvc, fourcc("YUYV"), c);
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().code, ErrorCode::Unsupported);
    EXPECT_EQ(missing.error().message,
              "format GREY is not offered (the camera offers MJPEG, YUYV)");
    auto none = chooseLibcameraFormat({fourcc("YU12"), fourcc("pBAA")}, fourcc("YU12"), {});
    ASSERT_FALSE(none.ok());
    EXPECT_EQ(none.error().message,
              "no format this driver can convert (the camera offers YU12, pBAA)");
}

TEST(LibcameraConfig, FrameDurationLimits) {
    EXPECT_EQ(frameDurationLimitsUs(30), (std::pair<std::int64_t, std::int64_t>{33333, 33333}));
    EXPECT_EQ(frameDurationLimitsUs(25), (std::pair<std::int64_t, std::int64_t>{40000, 40000}));
}

TEST(LibcameraContextTest, OneManagerPerProcess) {
    auto a = LibcameraContext::create();
    ASSERT_TRUE(a.ok()) << a.error().describe();
    // The library that runs is the one the driver was compiled against (0.0.3 on Debian 12, the
    // Raspberry Pi fork's on Raspberry Pi OS; its version carries a "+rpt..." suffix).
    const std::string v = LibcameraContext::version();
    EXPECT_EQ(v.rfind("v" + LibcameraContext::headerVersion(), 0), 0u) << v;
    EXPECT_TRUE(v.size() == 1 + LibcameraContext::headerVersion().size() ||
                v[1 + LibcameraContext::headerVersion().size()] == '+')
        << v;  // "v0.0.3" must not pass for "v0.0.30"
    auto b = LibcameraContext::create();
    ASSERT_FALSE(b.ok());  // libcamera itself would abort the process here
    EXPECT_EQ(b.error().code, ErrorCode::Busy);
    EXPECT_NE(b.error().message.find("already runs in this process"), std::string::npos);
    a->reset();
    auto c = LibcameraContext::create();
    EXPECT_TRUE(c.ok());
}

TEST(LibcameraSourceTest, ClearErrorsWhenTheCameraIsNotThere) {
    auto ctx = LibcameraContext::create();
    ASSERT_TRUE(ctx.ok()) << ctx.error().describe();
    const auto cameras = (*ctx)->cameras();
    const std::string beyond = std::to_string(cameras.size() + 3);
    const std::string there = cameras.empty() ? "no cameras found" : "cameras: ";

    LibcameraSource byIndex(*ctx, beyond);
    auto r = byIndex.configure({});
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::NotFound);
    EXPECT_NE(r.error().message.find("libcamera: no camera #" + beyond + " (" + there),
              std::string::npos)
        << r.error().message;
    EXPECT_EQ(byIndex.start().error().code, ErrorCode::NotFound);
    EXPECT_EQ(byIndex.nextFrame(10ms).error().code, ErrorCode::InvalidArgument);
    EXPECT_EQ(byIndex.name(), "libcamera:" + beyond);

    LibcameraSource byId(*ctx, "/base/no/such/camera@0");
    auto i = byId.configure({});
    ASSERT_FALSE(i.ok());
    EXPECT_EQ(i.error().code, ErrorCode::NotFound);
    EXPECT_NE(i.error().message.find("libcamera: no camera '/base/no/such/camera@0' (" + there),
              std::string::npos);

    LibcameraSource first(*ctx, "");
    auto f = first.configure({});
    if (cameras.empty()) {
        ASSERT_FALSE(f.ok());
        EXPECT_EQ(f.error().code, ErrorCode::NotFound);
        EXPECT_EQ(f.error().message, "libcamera: no cameras found");
    } else {
        EXPECT_TRUE(f.ok()) << f.error().describe();  // a machine with a camera configures it
    }
    first.stop();  // harmless when never started
}

TEST(LibcameraSourceTest, BadConfigIsRefusedBeforeLookingForACamera) {
    auto ctx = LibcameraContext::create();
    ASSERT_TRUE(ctx.ok());
    LibcameraSource src(*ctx, "");
    SourceConfig c;
    c.bufferCount = 99;
    auto r = src.configure(c);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(r.error().message.find("buffer count 99"), std::string::npos);
}

TEST(LibcameraSourceTest, TheFactoryMakesOneContextAndReportsNoCamera) {
    SourceEnvironment env;
    env.v4l2 = makeLinuxV4l2System("/nonexistent-dev");
    auto r = openSource("libcamera:7", env);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::NotFound);
    EXPECT_NE(r.error().message.find("source: libcamera:7: libcamera: no camera #7"),
              std::string::npos)
        << r.error().message;
    ASSERT_NE(env.libcamera, nullptr);
    const auto kept = env.libcamera;
    auto again = openSource("libcamera:8", env);
    EXPECT_EQ(env.libcamera, kept);  // the same context: libcamera allows one
    if (kept->cameras().empty()) {
        auto none = openSource("auto", env);
        ASSERT_FALSE(none.ok());
        EXPECT_EQ(none.error().message,
                  "source: auto: no camera found (libcamera: no cameras; V4L2: no video devices)");
    }
}

TEST(LibcameraLog, ParsesItsStreamFormat) {
    // Lines as libcamera 0.0.3 writes them (log.cpp: time, thread, severity padded to 5,
    // category, file:line, message), with and without its colours.
    auto l = parseLibcameraLogLine("[0:01:02.123456789] [4242]  INFO Camera camera_manager.cpp:297 libcamera v0.0.3");
    EXPECT_EQ(l.level, LibraryLogLevel::Info);
    EXPECT_EQ(l.text, "Camera libcamera v0.0.3");
    l = parseLibcameraLogLine("[0:00:00.5] [7] \x1b[1;33m WARN \x1b[1;32mV4L2 \x1b[1;34mv4l2_videodevice.cpp:1 \x1b[0mno buffers");
    EXPECT_EQ(l.level, LibraryLogLevel::Warn);
    EXPECT_EQ(l.text, "V4L2 no buffers");
    EXPECT_EQ(parseLibcameraLogLine("[1] [2] ERROR IPAManager ipa_manager.cpp:9 x").level, LibraryLogLevel::Error);
    EXPECT_EQ(parseLibcameraLogLine("[1] [2] FATAL Camera c.cpp:9 gone").level, LibraryLogLevel::Error);
    EXPECT_EQ(parseLibcameraLogLine("[1] [2] DEBUG Camera c.cpp:9 y").level, LibraryLogLevel::Debug);
    // Anything else is kept whole (escapes removed), at Info.
    l = parseLibcameraLogLine("\x1b[31msomething else\x1b[0m");
    EXPECT_EQ(l.level, LibraryLogLevel::Info);
    EXPECT_EQ(l.text, "something else");
}

TEST(LibcameraLog, TheManagersOwnLinesReachTheSinkWithoutColours) {
    // Its own process (CTest runs each test alone): libcamera reads LIBCAMERA_LOG_LEVELS once,
    // when its logger starts, so this raises the tests' *:ERROR to INFO before anything logs.
    ::setenv("LIBCAMERA_LOG_LEVELS", "*:INFO", 1);
    ::unsetenv("LIBCAMERA_LOG_NO_COLOR");
    std::vector<LibraryLogLine> lines;
    std::mutex m;
    routeLibcameraLog([&](const LibraryLogLine &l) {
        std::lock_guard<std::mutex> lock(m);
        lines.push_back(l);
    });
    {
        auto ctx = LibcameraContext::create();
        ASSERT_TRUE(ctx) << ctx.error().message;
    }
    std::lock_guard<std::mutex> lock(m);
    ASSERT_FALSE(lines.empty());
    bool version = false;
    for (const auto &l : lines) {
        EXPECT_EQ(l.text.find('\x1b'), std::string::npos) << l.text;
        if (l.text == "Camera libcamera " + LibcameraContext::version()) {
            version = true;
            EXPECT_EQ(l.level, LibraryLogLevel::Info);
        }
    }
    EXPECT_TRUE(version) << lines.front().text;
}

}  // namespace
