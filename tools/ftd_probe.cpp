// ftd-probe: what cameras does this machine have, and do they deliver frames?
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "drivers/camera/open_source.hpp"
#include "drivers/libcamera/libcamera_source.hpp"
#include "drivers/sinks/frame_sink.hpp"
#include "drivers/v4l2/simulated_v4l2.hpp"
#include "drivers/v4l2/v4l2_query.hpp"
#include "common/cli/cli.hpp"

using namespace ftd;
using namespace ftd::drivers;

namespace {

std::string fpsList(const std::vector<double> &fps) {
    std::ostringstream os;
    for (std::size_t i = 0; i < fps.size(); ++i) os << (i ? ", " : "") << fps[i];
    return os.str();
}

void printV4l2(V4l2System &system, const std::string &where) {
    const auto entries = probeV4l2Devices(system);
    if (entries.empty()) {
        std::cout << "V4L2: no video devices (" << where << "/video* absent)\n";
        return;
    }
    std::cout << "V4L2 devices (" << where << "):\n";
    for (const auto &e : entries) {
        if (!e.info) {
            std::cout << "  " << e.path << ": cannot be queried: " << e.error << "\n";
            continue;
        }
        const auto &i = *e.info;
        std::cout << "  " << e.path << ": " << i.card << " (driver " << i.driver << ", bus "
                  << i.busInfo
                  << ")\n    capabilities: " << describeV4l2Capabilities(i.capabilities)
                  << (i.usable() ? "" : "  [not usable for capture]") << "\n";
        for (const auto &f : i.formats) {
            std::cout << "    " << fourccToString(f.fourcc) << " '" << f.description << "'"
                      << (f.pixelFormat ? "" : " (not convertible)") << ":";
            for (std::size_t k = 0; k < f.sizes.size(); ++k) {
                const auto &s = f.sizes[k];
                std::cout << (k ? ";" : "") << " " << s.width << "x" << s.height;
                if (!s.fps.empty())
                    std::cout << " @ " << fpsList(s.fps) << " fps";
                else if (s.maxFps > 0)
                    std::cout << " @ up to " << s.maxFps << " fps";
            }
            if (f.range)
                std::cout << " " << f.range->minWidth << "x" << f.range->minHeight << " to "
                          << f.range->maxWidth << "x" << f.range->maxHeight << " (steps "
                          << f.range->stepWidth << "x" << f.range->stepHeight << ")";
            std::cout << "\n";
        }
    }
}

void printLibcamera(SourceEnvironment &env) {
    auto ctx = env.libcameraContext();
    if (!ctx) {
        std::cout << "libcamera: not available (" << ctx.error().message << ")\n";
        return;
    }
    const auto cams = (*ctx)->cameras();
    if (cams.empty()) {
        std::cout << "libcamera " << LibcameraContext::version() << ": no cameras\n";
        return;
    }
    std::cout << "libcamera " << LibcameraContext::version() << " cameras:\n";
    for (std::size_t i = 0; i < cams.size(); ++i) {
        const auto &c = cams[i];
        std::cout << "  " << i << ": " << c.id;
        if (!c.model.empty()) std::cout << " (" << c.model << ")";
        if (!c.location.empty()) std::cout << " [" << c.location << "]";
        std::cout << "\n";
        for (const auto &f : c.formats) std::cout << "    " << f << "\n";
    }
}

int capture(const std::string &uri, long frames, long timeoutMs, const std::string &out,
            SourceEnvironment &env) {
    auto src = openSource(uri, env);
    if (!src) {
        std::cerr << "ftd-probe: " << src.error().describe() << "\n";
        return 1;
    }
    FrameSource &s = **src;
    std::unique_ptr<FrameSink> sink;
    if (!out.empty()) {
        auto made = makeSink(out);
        if (!made) {
            std::cerr << "ftd-probe: " << made.error().message << "\n";
            return 2;
        }
        sink = std::move(*made);
    }
    if (auto ok = s.start(); !ok) {
        std::cerr << "ftd-probe: " << ok.error().describe() << "\n";
        return 1;
    }
    long got = 0, timeouts = 0, errors = 0;
    std::uint64_t dropped = 0;
    std::string lastError;
    cv::Size size;
    PixelFormat format = PixelFormat::Bgr24;
    const auto t0 = std::chrono::steady_clock::now();
    for (long attempts = 0; got < frames && attempts < frames * 2 + 10; ++attempts) {
        auto f = s.nextFrame(std::chrono::milliseconds(timeoutMs));
        if (!f) {
            lastError = f.error().describe();
            if (f.error().code == ErrorCode::Timeout) {
                ++timeouts;
                continue;
            }
            if (f.error().code == ErrorCode::Disconnected) break;
            ++errors;
            continue;
        }
        ++got;
        dropped += f->dropped();
        size = f->size();
        format = f->pixelFormat();
        auto bgr = f->bgr();
        if (!bgr) {
            ++errors;
            lastError = bgr.error().describe();
            continue;
        }
        if (sink) {
            if (sink->framesWritten() == 0 && !sink->open({bgr->cols, bgr->rows, 25}).ok()) {
                std::cerr << "ftd-probe: cannot open " << out << "\n";
                return 1;
            }
            if (auto w = sink->write(*bgr, f->timestamp()); !w) {
                ++errors;
                lastError = w.error().message;
            }
        }
    }
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    s.stop();
    if (sink) {
        if (auto c = sink->close(); !c) std::cerr << "ftd-probe: " << c.error().message << "\n";
    }
    std::printf(
        "source   %s\nframes   %ld captured (%s %dx%d), %llu dropped, %ld timeouts, %ld "
        "errors in %.2f s (%.1f fps)\n",
        s.name().c_str(), got, std::string(toString(format)).c_str(), size.width, size.height,
        static_cast<unsigned long long>(dropped), timeouts, errors, secs,
        secs > 0 ? got / secs : 0.0);
    if (!lastError.empty()) std::printf("last     %s\n", lastError.c_str());
    if (sink)
        std::printf("written  %lld frames to %s\n", static_cast<long long>(sink->framesWritten()),
                    sink->name().c_str());
    return got > 0 ? 0 : 1;
}

}  // namespace

static int run(int argc, char **argv) {
    cli::Parser args("ftd-probe", "[--capture URI [--frames N] [--out SINK]] [options]",
                     "Lists the cameras of this machine: V4L2 video nodes with their formats, "
                     "sizes and frame rates,\nand libcamera cameras with their viewfinder formats; "
                     "it says so when there are none (exit 0\neither way). With --capture, opens "
                     "a source by URI (v4l2:/dev/video0?width=640&height=480,\nlibcamera:0, "
                     "replay:clip.mp4?loop=1&realtime=1, auto; faults=... adds faults), captures "
                     "frames\nand reports what came (exit 1 when nothing did).");
    args.option("dev-dir", "DIR", "where to look for video nodes", std::string("/dev"));
    args.flag("no-libcamera", "do not start libcamera");
    args.flag("simulate",
              "also list a simulated camera as /dev/video0 (shows the output; for tests)");
    args.option("capture", "URI", "capture from this source instead of listing");
    args.option("frames", "N", "frames to capture", std::string("100"));
    args.option("timeout", "MS", "how long to wait for each frame", std::string("2000"));
    args.option("out", "SINK", "write captured frames to null, video:PATH or images:FOLDER");
    int code = 0;
    if (!args.parse(argc, argv, code)) return code;
    if (!args.positionals().empty()) {
        std::cerr << "ftd-probe: unexpected argument '" << args.positionals()[0]
                  << "' (see ftd-probe --help)\n";
        return 2;
    }
    // libcamera logs its start at INFO; keep the listing readable unless the user asked.
    ::setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", 0);

    SourceEnvironment env;
    const std::string devDir = args.get("dev-dir");
    env.useLibcamera = !args.isSet("no-libcamera");
    std::shared_ptr<SimV4l2System> sim;
    if (args.isSet("simulate")) {
        sim = std::make_shared<SimV4l2System>();
        sim->addCamera("/dev/video0");
        env.v4l2 = sim;
    } else {
        env.v4l2 = makeLinuxV4l2System(devDir);
    }
    try {
        if (args.has("capture")) {
            return capture(args.get("capture"), args.getInt("frames", 1, 1000000),
                           args.getInt("timeout", 1, 600000),
                           args.has("out") ? args.get("out") : "", env);
        }
    } catch (const std::exception &e) {
        std::cerr << "ftd-probe: " << e.what() << "\n";
        return 2;
    }
    printV4l2(*env.v4l2, sim ? std::string("simulated") : devDir);
    if (env.useLibcamera)
        printLibcamera(env);
    else
        std::cout << "libcamera: not asked (--no-libcamera)\n";
    return 0;
}

int main(int argc, char **argv) {
    // Whatever a library throws on an input nobody tried ends as a message and status 1.
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        std::cerr << "ftd-probe: unexpected failure: " << e.what() << "\n";
        return 1;
    }
}
