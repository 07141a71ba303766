#include "drivers/camera/open_source.hpp"

#include "drivers/camera/source_uri.hpp"
#include "drivers/faults/faulty_source.hpp"
#include "drivers/replay/replay_source.hpp"
#include "drivers/v4l2/v4l2_query.hpp"
#include "drivers/v4l2/v4l2_source.hpp"

namespace ftd::drivers {

Result<std::shared_ptr<LibcameraContext>> SourceEnvironment::libcameraContext() {
    if (!useLibcamera)
        return makeError(ErrorCode::Unsupported, "libcamera is switched off in this environment");
    if (!libcamera) {
        auto ctx = LibcameraContext::create();
        if (!ctx) return ctx.error();
        libcamera = std::move(*ctx);
    }
    return libcamera;
}

namespace {

Error prefixed(const std::string &uri, const Error &e) {
    // Source errors already say which source ("v4l2 /dev/video0: ..."); the URI says how it was
    // asked for.
    return makeError(e.code, "source: " + uri + ": " + e.message, e.errnoValue);
}

Result<std::unique_ptr<FrameSource>> configured(std::unique_ptr<FrameSource> src,
                                                const SourceUri &uri) {
    auto fmt = src->configure(uri.config);
    if (!fmt) return prefixed(uri.text, fmt.error());
    return src;
}

Result<std::unique_ptr<FrameSource>> openAuto(const SourceUri &uri, SourceEnvironment &env) {
    std::string looked;
    if (env.useLibcamera) {
        auto ctx = env.libcameraContext();
        if (!ctx) {
            looked = "libcamera: " + ctx.error().message;
        } else if ((*ctx)->cameras().empty()) {
            looked = "libcamera: no cameras";
        } else {
            std::unique_ptr<FrameSource> src = std::make_unique<LibcameraSource>(*ctx, "");
            auto fmt = src->configure(uri.config);
            if (fmt) return src;
            looked = "libcamera: " + fmt.error().message;
        }
    } else {
        looked = "libcamera: switched off";
    }
    std::string v4l2Seen;
    if (env.v4l2) {
        for (const auto &entry : probeV4l2Devices(*env.v4l2)) {
            if (!entry.info || !entry.info->usable()) {
                v4l2Seen +=
                    (v4l2Seen.empty() ? "" : ", ") + entry.path +
                    (entry.info ? " (not a usable capture node)" : " (" + entry.error + ")");
                continue;
            }
            std::unique_ptr<FrameSource> src = std::make_unique<V4l2Source>(env.v4l2, entry.path);
            auto fmt = src->configure(uri.config);
            if (fmt) return src;
            v4l2Seen += (v4l2Seen.empty() ? "" : ", ") + fmt.error().message;
        }
    }
    looked += "; V4L2: " + (v4l2Seen.empty() ? std::string("no video devices") : v4l2Seen);
    return makeError(ErrorCode::NotFound,
                     "source: " + uri.text + ": no camera found (" + looked + ")");
}

}  // namespace

Result<std::unique_ptr<FrameSource>> openSource(std::string_view text, SourceEnvironment &env) {
    auto parsed = parseSourceUri(text);
    if (!parsed) return parsed.error();
    const SourceUri &uri = *parsed;
    auto withFaults = [&](std::unique_ptr<FrameSource> src) -> std::unique_ptr<FrameSource> {
        if (!uri.faults) return src;
        return std::make_unique<FaultySource>(std::move(src), *uri.faults, env.clock);
    };
    std::unique_ptr<FrameSource> src;
    switch (uri.kind) {
        case SourceKind::Auto: {
            // Finding the camera means configuring it; the fault wrapper then configures again
            // to learn the frame rate.
            auto found = openAuto(uri, env);
            if (!found || !uri.faults) return found;
            return configured(withFaults(std::move(*found)), uri);
        }
        case SourceKind::V4l2:
            if (!env.v4l2)
                return makeError(ErrorCode::Unsupported,
                                 "source: " + uri.text + ": V4L2 is not available here");
            src = std::make_unique<V4l2Source>(env.v4l2, uri.target);
            break;
        case SourceKind::Libcamera: {
            auto ctx = env.libcameraContext();
            if (!ctx) return prefixed(uri.text, ctx.error());
            src = std::make_unique<LibcameraSource>(*ctx, uri.target);
            break;
        }
        case SourceKind::Replay:
            src = std::make_unique<ReplaySource>(uri.replay, env.clock);
            break;
    }
    return configured(withFaults(std::move(src)), uri);
}

}  // namespace ftd::drivers
