// The fault matrix: every fault the injector makes (drivers/faults/fault_spec.hpp), each under the
// daemon, each with its expected behaviour, as one table (kMatrix; the same table as markdown in
// tests/firmware/README.md). Each row replays the first 10 s of cap13 (a real face, so that the
// avatar is driven and "drives again" can be seen) in real time through the fault injector, with
// the real tracker and the Renderer test double (the synthesis does not change how faults are
// handled), and checks what the daemon did through its counters (Metrics, the /metrics names),
// /healthz all along, and the UDP FAP stream, which records the state and the FAPs of every
// avatar frame:
//   Reports:   the frame is counted (dropped, duplicate, wrong size, bad) and the stream goes on;
//              the device state never leaves driving;
//   Recovers:  the source is lost (source_lost), the avatar holds the last expression and eases
//              to rest while idle frames keep coming, the source is retried and counted as
//              reconnected, and the visitor drives the avatar again.
// Fault frame indices count the frames pulled from the clip; driving starts after about 1.5 s
// (frame ~40: the tracker's first neutral needs 25 usable frames), so the faults that lose the
// source come at frame 100 and later.
#include <cmath>
#include <ostream>
#include <thread>

#include <gtest/gtest.h>

#include "firmware/daemon.hpp"
#include "firmware/fap_outputs.hpp"
#include "tests/firmware/fake_renderer.hpp"
#include "tests/firmware/http_client.hpp"

using namespace ftd;
using namespace ftd::firmware;
using namespace std::chrono_literals;

namespace {

constexpr int kClipFrames = 250;  // cap13 frames 0..249, 10 s at 25 fps

enum class Behaviour { Reports, Recovers };
constexpr std::uint64_t kSome = ~0ull;  // a count expected >= 1, not exactly

struct Row {
    const char *name;
    const char *faults;
    Behaviour behaviour;
    // Exact counts expected (Metrics): frames skipped as duplicates, rejected for their size,
    // not used at all (undecodable or wrong size), and source losses (each one reconnected).
    std::uint64_t duplicates, wrongSize, badFrames, losses;
    // Sequence gaps: at least the frames the injector dropped (a real-time replay also skips a
    // frame the capture thread was late for, as a camera does, so no exact count).
    std::uint64_t minSourceDropped;
    bool unplugs;  // a disconnect: the frames due while unplugged are never delivered
};

std::ostream &operator<<(std::ostream &o, const Row &r) { return o << r.name << " {" << r.faults << "}"; }

const Row kMatrix[] = {
    // name               faults                            behaviour           dup wrong bad loss minDrop unplugs
    {"none",              "",                               Behaviour::Reports,  0, 0, 0, 0, 0, false},
    {"drop_one",          "drop@60",                        Behaviour::Reports,  0, 0, 0, 0, 1, false},
    {"drop_three",        "drop@50,drop@51,drop@90",        Behaviour::Reports,  0, 0, 0, 0, 3, false},
    {"dup_one",           "dup@60",                         Behaviour::Reports,  1, 0, 0, 0, 0, false},
    {"dup_two",           "dup@60,dup@120",                 Behaviour::Reports,  2, 0, 0, 0, 0, false},
    {"corrupt",           "corrupt@60",                     Behaviour::Reports,  0, 1, 1, 0, 0, false},
    {"truncate",          "truncate@60",                    Behaviour::Reports,  0, 0, 1, 0, 0, false},
    {"stall_short",       "stall=150ms@60",                 Behaviour::Reports,  0, 0, 0, 0, 0, false},
    {"stall",             "stall=1500ms@100",               Behaviour::Recovers, 0, 0, 0, 1, 0, false},
    {"disconnect",        "disconnect=100+1s",              Behaviour::Recovers, 0, 0, 0, 1, 0, true},
    {"disconnect_twice",  "disconnect=100+1s,disconnect=150+25f", Behaviour::Recovers, 0, 0, 0, 2, 0, true},
    {"combined",          "drop@45,dup@50,corrupt@55,truncate@65,stall=1500ms@100,disconnect=140+1s",
                                                            Behaviour::Recovers, 1, 1, 2, 2, 1, true},
    // Random drops and duplicates: the seed fixes which pulled frames; at 5% of ~250 frames
    // each there are some of both (the counts shift with the frames a late capture skips).
    {"random_seeded",     "drop=0.05,dup=0.05,seed=42",     Behaviour::Reports, kSome, 0, 0, 0, 1, false},
};

double norm(const mpeg4::FapVector &f) {
    double s = 0;
    for (double v : f) s += v * v;
    return std::sqrt(s);
}

class FaultMatrix : public ::testing::TestWithParam<Row> {};

TEST_P(FaultMatrix, Behaves) {
    const Row &row = GetParam();
    auto rx = UdpFapReceiver::open(0);
    ASSERT_TRUE(rx) << rx.error().message;
    Config c;
    c.source.uri = "replay:" FTD_DATA_DIR "/cap13_edit2.mp4?realtime=1&last=" +
                   std::to_string(kClipFrames - 1);
    if (*row.faults) c.source.uri += std::string("&faults=") + row.faults;
    c.source.frameTimeoutMs = 500;
    c.source.retryInitialMs = 50;
    c.source.retryMaxMs = 200;
    c.tracker.landmarks = FTD_DLIB_LANDMARKS;
    c.http.port = 0;
    c.output.udp = "127.0.0.1:" + std::to_string(rx->port());
    auto created = Daemon::create(c, ftd::testing::fakeRendererFactory());
    ASSERT_TRUE(created) << created.error().message;
    Daemon &d = **created;

    std::vector<FapPacket> packets;
    std::atomic<bool> listening{true};
    std::thread listener([&] {
        while (listening) {
            if (auto p = rx->receive(50)) packets.push_back(*p);
        }
    });
    d.start();
    const int port = d.httpPort();
    // Never a dead daemon, whatever the fault: health checked all along (a source lost is not
    // a failure), and /healthz once in the middle.
    std::string unhealthy, healthz;
    const auto end = std::chrono::steady_clock::now() + 60s;
    while (!d.finished() && std::chrono::steady_clock::now() < end) {
        const auto [ok, why] = d.health();
        if (!ok && unhealthy.empty()) unhealthy = why;
        if (healthz.empty() && d.metrics().framesCaptured.load() >= kClipFrames / 2) {
            healthz = ftd::testing::httpGet(port, "/healthz");
        }
        std::this_thread::sleep_for(20ms);
    }
    ASSERT_TRUE(d.finished()) << "the clip did not end within 60 s";
    const std::string metrics = ftd::testing::httpGet(port, "/metrics");
    ASSERT_TRUE(d.stop());
    std::this_thread::sleep_for(100ms);
    listening = false;
    listener.join();
    const Metrics &m = d.metrics();

    EXPECT_EQ(unhealthy, "");
    EXPECT_NE(healthz.find("200 OK"), std::string::npos) << healthz;
    // Every frame captured is processed, counted bad, or dropped by the capture queue, once.
    EXPECT_EQ(m.framesProcessed.load() + m.framesQueueDropped.load() + m.badFrames.load(),
              m.framesCaptured.load());
    if (row.duplicates != kSome) {
        EXPECT_EQ(m.framesDuplicate.load(), row.duplicates);
    } else {
        EXPECT_GE(m.framesDuplicate.load(), 1u);
    }
    EXPECT_EQ(m.framesWrongSize.load(), row.wrongSize);
    EXPECT_EQ(m.badFrames.load(), row.badFrames);
    EXPECT_EQ(m.sourceLosses.load(), row.losses);
    EXPECT_EQ(m.reconnects.load(), row.losses);
    EXPECT_GE(m.framesSourceDropped.load(), row.minSourceDropped);
    if (!row.unplugs) {
        // Each frame of the clip was captured once or counted as a gap (a late capture thread
        // may miss the last frame or two: they are not followed by one that reports them).
        const auto seen = m.framesCaptured.load() + m.framesSourceDropped.load();
        EXPECT_LE(seen, static_cast<std::uint64_t>(kClipFrames));
        EXPECT_GE(seen, static_cast<std::uint64_t>(kClipFrames - 2));
    }
    EXPECT_NE(metrics.find("ftd_frames_duplicate_total " + std::to_string(m.framesDuplicate.load()) + "\n"),
              std::string::npos);
    EXPECT_NE(metrics.find("ftd_frames_wrong_size_total " + std::to_string(row.wrongSize) + "\n"),
              std::string::npos);
    EXPECT_NE(metrics.find("ftd_source_reconnects_total " + std::to_string(row.losses) + "\n"),
              std::string::npos);

    // What the avatar showed: the state of every output frame, each run of equal states once.
    ASSERT_FALSE(packets.empty());
    EXPECT_EQ(packets.size(), m.framesOutput.load());
    struct Run {
        std::string state;
        std::size_t first, last;  // packet indices
    };
    std::vector<Run> runs;
    for (std::size_t i = 0; i < packets.size(); ++i) {
        if (runs.empty() || runs.back().state != packets[i].state) {
            runs.push_back({packets[i].state, i, i});
        } else {
            runs.back().last = i;
        }
    }
    std::string joined;
    for (const auto &r : runs) joined += r.state + " ";
    SCOPED_TRACE("states: " + joined);
    EXPECT_EQ(runs.back().state, "driving") << "the visitor drives the avatar at the end";
    std::size_t firstDriving = 0;
    while (firstDriving < runs.size() && runs[firstDriving].state != "driving") ++firstDriving;
    ASSERT_LT(firstDriving, runs.size());
    std::size_t lostRuns = 0;
    for (std::size_t k = firstDriving; k < runs.size(); ++k) {
        const Run &r = runs[k];
        if (r.state == "driving" || r.state == "calibrating" || r.state == "face_lost") continue;
        if (r.state != "source_lost") {
            ADD_FAILURE() << "state " << r.state << " after driving";
            continue;
        }
        ++lostRuns;
        // Held, then eased to rest: the first idle frame shows the last expression driven
        // (the ease starts at 1), the last one the target at rest (every outage here is at
        // least 1 s, twice avatar.ease_seconds).
        ASSERT_GT(r.first, 0u);
        const double held = norm(packets[r.first - 1].faps);
        if (runs[k - 1].state == "driving") {
            EXPECT_GT(held, 0.0);
            EXPECT_NEAR(norm(packets[r.first].faps), held, 0.1 * held + 1.0) << "not held";
        }
        EXPECT_EQ(norm(packets[r.last].faps), 0.0) << "not eased to rest";
        EXPECT_GE(r.last - r.first + 1, 5u) << "idle frames stopped coming while the source was lost";
    }
    if (row.behaviour == Behaviour::Reports) {
        // No state change from the fault: once driving, driving to the end.
        EXPECT_EQ(runs.size(), firstDriving + 1);
    } else {
        EXPECT_EQ(lostRuns, row.losses);
    }
}

INSTANTIATE_TEST_SUITE_P(Rows, FaultMatrix, ::testing::ValuesIn(kMatrix),
                         [](const ::testing::TestParamInfo<Row> &info) { return info.param.name; });

}  // namespace
