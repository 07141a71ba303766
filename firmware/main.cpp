// ftd-puppet: the kiosk's daemon. Camera -> face tracker -> FAPs -> FTD synthesis of the stored
// target -> MJPEG/HTTP status page, video file, .fap recording, UDP FAP stream.
//
//   ftd-puppet --config FILE [--set SECTION.KEY=VALUE]... [--source URI] [--port N] ...
//
// Signals: SIGINT/SIGTERM stop cleanly (files finished), SIGHUP reloads the config file, the
// model and the target without dropping the stream (a bad reload keeps the running setup).
// Under systemd: sd_notify READY=1, RELOADING=1, STOPPING=1, STATUS=, and WATCHDOG=1 pings
// while the pipeline is alive. A reload is loaded on a thread of its own, so signals and the
// watchdog are served while it loads, and a stop during it does not wait for it.
#include <signal.h>
#include <unistd.h>
#include <systemd/sd-daemon.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <mutex>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <thread>
#include <filesystem>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "firmware/config.hpp"
#include "firmware/daemon.hpp"
#include "firmware/listen_socket.hpp"
#include "firmware/log.hpp"
#include "firmware/renderer.hpp"
#include "common/cli/cli.hpp"

using namespace ftd;
using namespace ftd::firmware;

namespace {

std::vector<std::string> overridesFrom(const cli::Parser &args) {
    std::vector<std::string> o = args.all("set");
    const std::pair<const char *, const char *> shortcuts[] = {
        {"source", "source.uri"},          {"model", "avatar.model"},
        {"target", "avatar.target"},       {"port", "http.port"},
        {"bind", "http.bind"},             {"video", "output.video"},
        {"fap", "output.fap"},             {"udp", "output.udp"},
        {"stop-after", "pipeline.stop_after_seconds"}};
    const std::string cwd = std::filesystem::current_path().string();
    for (const auto &[flag, key] : shortcuts) {
        if (!args.has(flag)) continue;
        std::string v = args.get(flag);
        // Paths typed on the command line are relative to where the command runs (paths in the
        // file are relative to the file).
        const std::string k = flag;
        if ((k == "model" || k == "target" || k == "fap") && !v.empty() && v[0] != '/') {
            v = cwd + "/" + v;
        }
        const bool number = !v.empty() && v.find_first_not_of("0123456789.") == std::string::npos;
        // Paths and URIs are strings even when they look like JSON (e.g. "null").
        o.push_back(std::string(key) + "=" + (number ? v : "\"" + v + "\""));
    }
    return o;
}

// A reload being loaded on a thread of its own: the config file, then the setup (dlib's model,
// the model file, the portrait's enrolment: seconds). The thread owns everything it reads, so
// the control loop can leave it behind on a stop.
struct ReloadJob {
    std::atomic<bool> done{false};
    Result<Config> config = makeError(ErrorCode::Internal, "not loaded");
    Result<Setup> setup = makeError(ErrorCode::Internal, "not loaded");
};

std::shared_ptr<ReloadJob> startReload(const std::string &path, const std::vector<std::string> &overrides,
                                       RendererFactory factory) {
    auto job = std::make_shared<ReloadJob>();
    std::thread([job, path, overrides, factory = std::move(factory)] {
        try {
            job->config = loadConfig(path, overrides);
            if (job->config) job->setup = loadSetup(*job->config, factory);
        } catch (const std::exception &e) {
            job->setup = makeError(ErrorCode::Internal, std::string("reload: ") + e.what());
        }
        job->done = true;
    }).detach();
    return job;
}

// The operator's reload and target controls (POST /control/..., from HTTP threads) for the
// control loop, which owns reloads: a mailbox, taken each slice.
struct ControlInbox {
    std::mutex mutex;
    bool reload = false;
    std::string target;  // a portrait's path to switch to; "" none
};

Daemon::ControlHandler controlHandler(ControlInbox &inbox, const Config &config) {
    const std::string dir = portraitsDir(config.avatar);
    return [&inbox, dir](const std::string &action, const std::string &body) -> ControlAnswer {
        if (action == "reload") {
            std::lock_guard<std::mutex> lock(inbox.mutex);
            inbox.reload = true;
            return {202, "reload started"};
        }
        std::string name = body;
        while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back()))) name.pop_back();
        // Only a name from the folder's own list: no paths, so no way out of the folder.
        const auto names = listPortraits(dir);
        if (name.find('/') != std::string::npos ||
            std::find(names.begin(), names.end(), name) == names.end()) {
            std::string shown = name.substr(0, 60);
            for (char &c : shown) c = std::isprint(static_cast<unsigned char>(c)) ? c : '?';
            return {404, "no portrait '" + shown + "' in " + dir + " (avatar.targets_dir)"};
        }
        std::lock_guard<std::mutex> lock(inbox.mutex);
        inbox.target = dir + "/" + name;
        return {202, "switching to " + name};
    };
}

// --check: everything the daemon would refuse at start that can be tried without a camera,
// each problem on its own line, exit 2 if any. The HTTP socket is opened and closed again (a
// name that does not resolve, an address this machine lacks, a port in use, with the system's
// reason); the setup is loaded as at start (dlib's landmarks, the model's header, size and
// checksum, the portrait decoded and its face found), which takes a few seconds.
int check(const std::string &path, const Config &config) {
    bool ok = true;
    if (config.http.enabled) {
        if (auto fd = openListener(config.http.bind, config.http.port); fd) {
            ::close(*fd);
        } else {
            std::cerr << "ftd-puppet: " << fd.error().message << "\n";
            ok = false;
        }
    }
    if (auto setup = loadSetup(config, makeRenderer); !setup) {
        std::cerr << "ftd-puppet: " << setup.error().message << "\n";
        ok = false;
    }
    if (!config.http.controlTokenFile.empty()) {
        if (auto token = readControlToken(config.http.controlTokenFile); !token) {
            std::cerr << "ftd-puppet: " << token.error().message << "\n";
            ok = false;
        }
    }
    if (!ok) return 2;
    std::cout << "config: " << path << ": ok\n";
    return 0;
}

int run(int argc, char **argv) {
    cli::Parser args("ftd-puppet", "--config FILE [options]",
                     "The FTD kiosk daemon: camera -> tracker -> FAPs -> FTD synthesis -> outputs.\n"
                     "Keys: config/README.md. SIGHUP reloads; SIGINT/SIGTERM stop.");
    args.option("config", "FILE", "the JSON configuration (e.g. /etc/ftd-puppet/ftd-puppet.json)");
    args.option("set", "SECTION.KEY=VALUE", "override one key (VALUE is JSON or a word)", std::nullopt, true);
    args.option("source", "URI",
                "shortcut for --set source.uri=URI: auto, v4l2:DEV, libcamera:N,\n"
                "replay:CLIP, or udp:[HOST:]PORT to render the FAPs another ftd-puppet\nsends (its --udp)");
    args.option("model", "F.ftd", "shortcut for --set avatar.model=...");
    args.option("target", "IMAGE", "shortcut for --set avatar.target=...");
    args.option("port", "N", "shortcut for --set http.port=N");
    args.option("bind", "ADDR", "shortcut for --set http.bind=ADDR");
    args.option("video", "OUT.mp4", "shortcut for --set output.video=...");
    args.option("fap", "OUT.fap", "shortcut for --set output.fap=...");
    args.option("udp", "HOST:PORT", "shortcut for --set output.udp=...");
    args.option("stop-after", "S", "shortcut for --set pipeline.stop_after_seconds=S");
    args.flag("check", "validate the configuration, the HTTP address and port, the model and the\n"
              "target (decoded, a face found) without a camera; exit 2 on any problem");
    int code = 0;
    if (!args.parse(argc, argv, code)) return code;
    log::routeLibraryLogs();
    if (!args.has("config")) {
        std::cerr << "ftd-puppet: --config FILE is required (see --help)\n";
        return 2;
    }
    const std::string path = args.get("config");
    const auto overrides = overridesFrom(args);
    auto config = loadConfig(path, overrides);
    if (!config) {
        std::cerr << config.error().message << "\n";
        return 2;
    }
    if (args.isSet("check")) return check(path, *config);
    log::setLevel(config->logLevel);
    auto statusLevelOf = [](const Config &c) {
        return c.statusLogLevel == "info" ? log::Level::Info : log::Level::Debug;
    };
    log::Level statusLevel = statusLevelOf(*config);

    // Signals are taken synchronously by this thread (sigtimedwait): every thread started from
    // here on inherits the blocked mask, so no handler runs inside the pipeline.
    sigset_t signals;
    sigemptyset(&signals);
    for (int s : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&signals, s);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    signal(SIGPIPE, SIG_IGN);

    log::info("starting: source " + config->source.uri + ", model " + config->avatar.model +
              ", target " + config->avatar.target);
    auto daemon = Daemon::create(*config, makeRenderer);
    if (!daemon) {
        log::error(daemon.error().message);
        return 1;
    }
    Daemon &d = **daemon;
    ControlInbox inbox;
    d.setControlHandler(controlHandler(inbox, *config));
    // The portrait the operator chose stays chosen through later reloads of the file, once it
    // loaded; one that failed to load (no face in it, say) is dropped with its reload.
    std::string chosenTarget, wantedTarget;
    auto reloadOverrides = [&] {
        std::vector<std::string> o = overrides;
        const std::string &t = wantedTarget.empty() ? chosenTarget : wantedTarget;
        if (!t.empty()) o.push_back("avatar.target=" + nlohmann::json(t).dump());
        return o;
    };
    d.start();
    if (d.httpPort() > 0) {
        log::info("status page: http://" + config->http.bind + ":" + std::to_string(d.httpPort()) + "/");
    }
    sd_notify(0, "READY=1\nSTATUS=running");
    std::uint64_t watchdogUsec = 0;
    const bool watchdog = sd_watchdog_enabled(0, &watchdogUsec) > 0;
    const auto started = std::chrono::steady_clock::now();
    auto lastPing = started, lastLog = started;
    const double stopAfter = config->pipeline.stopAfterSeconds;
    int exitCode = 0;
    std::shared_ptr<ReloadJob> reload;
    bool reloadAgain = false;
    while (true) {
        timespec slice{0, 100'000'000};
        const int sig = sigtimedwait(&signals, nullptr, &slice);
        const auto now = std::chrono::steady_clock::now();
        if (sig == SIGINT || sig == SIGTERM) {
            log::info(std::string("stopping: ") + (sig == SIGINT ? "SIGINT" : "SIGTERM"));
            if (reload) log::info("stopping: the reload in progress is abandoned");
            break;
        }
        bool reloadAsked = sig == SIGHUP;
        {
            std::lock_guard<std::mutex> lock(inbox.mutex);
            if (inbox.reload) log::info("reload: asked by the operator");
            if (!inbox.target.empty()) {
                log::info("target: the operator chose " + inbox.target);
                wantedTarget = inbox.target;
            }
            reloadAsked = reloadAsked || inbox.reload || !inbox.target.empty();
            inbox.reload = false;
            inbox.target.clear();
        }
        if (reloadAsked) {
            if (reload) {
                reloadAgain = true;  // the file may have changed again since the load began
            } else {
                sd_notify(0, "RELOADING=1");
                log::info("reload: reading " + path);
                reload = startReload(path, reloadOverrides(), d.factory());
            }
        }
        if (reload && reload->done) {
            Result<void> applied = !reload->config ? Result<void>(reload->config.error())
                                   : !reload->setup ? Result<void>(reload->setup.error())
                                                    : d.applyReload(*reload->config, std::move(*reload->setup));
            if (applied) {
                log::setLevel(reload->config->logLevel);
                statusLevel = statusLevelOf(*reload->config);
                log::info("reload: applied");
                if (!wantedTarget.empty()) chosenTarget = reload->config->avatar.target;
            } else {
                ++d.metrics().reloadFailures;
                log::error("reload: kept the running setup: " + applied.error().message);
            }
            if (!reloadAgain) wantedTarget.clear();  // taken (or refused) with this reload
            reload.reset();
            if (reloadAgain) {
                reloadAgain = false;
                log::info("reload: reading " + path + " again (another SIGHUP came)");
                reload = startReload(path, reloadOverrides(), d.factory());
            } else {
                sd_notify(0, "READY=1\nSTATUS=running");
            }
        }
        if (d.finished()) {
            const auto [alive, why] = d.health();
            if (!alive) {
                log::error(why);
                exitCode = 1;
            }
            log::info("stopping: the source ended");
            break;
        }
        if (stopAfter > 0 && std::chrono::duration<double>(now - started).count() >= stopAfter) {
            log::info("stopping: pipeline.stop_after_seconds reached");
            break;
        }
        if (watchdog && now - lastPing >= std::chrono::microseconds(watchdogUsec / 2)) {
            // Pinged only while the pipeline is alive, so a wedged pipeline gets restarted.
            if (d.health().first) sd_notify(0, "WATCHDOG=1");
            lastPing = now;
        }
        if (now - lastLog >= std::chrono::seconds(10)) {
            lastLog = now;
            Metrics &m = d.metrics();
            char line[256];
            std::snprintf(line, sizeof line,
                          "%s: %.1f fps, latency %.1f ms, captured %llu, output %llu, dropped %llu",
                          toString(m.state()), m.outputFps(), m.stage(Stage::EndToEnd).ewma * 1e3,
                          static_cast<unsigned long long>(m.framesCaptured.load()),
                          static_cast<unsigned long long>(m.framesOutput.load()),
                          static_cast<unsigned long long>(m.framesQueueDropped.load() +
                                                          m.framesSourceDropped.load() +
                                                          m.renderJobsDropped.load()));
            log::write(statusLevel, line);
            sd_notify(0, (std::string("STATUS=") + line).c_str());
        }
    }
    sd_notify(0, "STOPPING=1");
    const auto stopStart = std::chrono::steady_clock::now();
    if (auto stopped = d.stop(); !stopped) {
        log::error(stopped.error().message);
        exitCode = 1;
    }
    Metrics &m = d.metrics();
    char line[320];
    std::snprintf(line, sizeof line,
                  "stopped in %.0f ms: captured %llu, processed %llu, output %llu, queue drops %llu, "
                  "render drops %llu, source drops %llu, source losses %llu, reconnects %llu",
                  std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - stopStart).count(),
                  static_cast<unsigned long long>(m.framesCaptured.load()),
                  static_cast<unsigned long long>(m.framesProcessed.load()),
                  static_cast<unsigned long long>(m.framesOutput.load()),
                  static_cast<unsigned long long>(m.framesQueueDropped.load()),
                  static_cast<unsigned long long>(m.renderJobsDropped.load()),
                  static_cast<unsigned long long>(m.framesSourceDropped.load()),
                  static_cast<unsigned long long>(m.sourceLosses.load()),
                  static_cast<unsigned long long>(m.reconnects.load()));
    log::info(line);
    if (reload && !reload->done) {
        // The outputs are finished; the load still running cannot be interrupted (dlib reads its
        // model in one call). Leave now rather than wait, and without running the destructors of
        // libraries that thread may be inside.
        std::fflush(nullptr);
        std::_Exit(exitCode);
    }
    return exitCode;
}

}  // namespace

int main(int argc, char **argv) {
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        std::cerr << "ftd-puppet: " << e.what() << "\n";
        return 1;
    }
}
