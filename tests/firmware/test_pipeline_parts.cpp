// The pipeline's parts without a camera: the drop-oldest queue, the frame screen, the state
// machine and its easing, the metrics text, and the FAP packet format.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <cstring>

#include <gtest/gtest.h>

#include "firmware/bounded_queue.hpp"
#include "firmware/device_state.hpp"
#include "firmware/fap_outputs.hpp"
#include "firmware/frame_screen.hpp"
#include "firmware/metrics.hpp"

using namespace ftd;
using namespace ftd::firmware;

namespace {

TEST(BoundedQueue, DropsTheOldestWhenFull) {
    BoundedQueue<int> q(2);
    EXPECT_FALSE(q.push(1));
    EXPECT_FALSE(q.push(2));
    EXPECT_TRUE(q.push(3));  // 1 goes
    EXPECT_EQ(q.drops(), 1u);
    EXPECT_EQ(q.pop(std::chrono::milliseconds(0)), 2);
    EXPECT_EQ(q.pop(std::chrono::milliseconds(0)), 3);
    EXPECT_EQ(q.pop(std::chrono::milliseconds(10)), std::nullopt);
}

TEST(BoundedQueue, CloseWakesTheConsumerAndDrains) {
    BoundedQueue<int> q(4);
    q.push(7);
    std::thread closer([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        q.close();
    });
    EXPECT_EQ(q.pop(std::chrono::seconds(5)), 7);
    const auto t = std::chrono::steady_clock::now();
    EXPECT_EQ(q.pop(std::chrono::seconds(5)), std::nullopt);
    EXPECT_LT(std::chrono::steady_clock::now() - t, std::chrono::seconds(2));
    closer.join();
    EXPECT_FALSE(q.push(8));
    EXPECT_TRUE(q.closed());
}

TEST(BoundedQueue, ASlowConsumerSeesTheNewest) {
    BoundedQueue<int> q(2);
    for (int i = 0; i < 100; ++i) q.push(i);
    EXPECT_EQ(q.drops(), 98u);
    EXPECT_EQ(q.pop(std::chrono::milliseconds(0)), 98);
}

track::TrackResult faceWith(bool faps, track::CalibrationPhase phase, double value = 0) {
    track::TrackResult r;
    r.state = track::TrackState::Tracking;
    r.calibration = phase;
    r.hasFaps = faps;
    r.faps.fill(value);
    return r;
}
track::TrackResult noFace() {
    track::TrackResult r;
    r.state = track::TrackState::Searching;
    return r;
}

using std::chrono::milliseconds;

TEST(FrameScreen, SkipsAFrameDeliveredTwice) {
    FrameScreen s;
    EXPECT_EQ(s.check(7, milliseconds(280), {64, 48}), FrameScreen::Verdict::Accept);
    EXPECT_EQ(s.check(7, milliseconds(280), {64, 48}), FrameScreen::Verdict::Duplicate);
    EXPECT_EQ(s.check(8, milliseconds(320), {64, 48}), FrameScreen::Verdict::Accept);
    // The same sequence number with another time stamp is not the same frame.
    EXPECT_EQ(s.check(8, milliseconds(360), {64, 48}), FrameScreen::Verdict::Accept);
    // After a restart sequence numbers start afresh: nothing before it is a duplicate.
    s.restart();
    EXPECT_EQ(s.check(8, milliseconds(360), {64, 48}), FrameScreen::Verdict::Accept);
}

TEST(FrameScreen, RejectsAFrameOfAnotherSizeAndFollowsARealChange) {
    FrameScreen s;
    EXPECT_EQ(s.check(0, milliseconds(0), {64, 48}), FrameScreen::Verdict::Accept);
    EXPECT_EQ(s.check(1, milliseconds(40), {32, 24}), FrameScreen::Verdict::WrongSize);
    EXPECT_EQ(s.check(2, milliseconds(80), {64, 48}), FrameScreen::Verdict::Accept);
    // A camera that changed size: kSettle frames in a row of the new size.
    EXPECT_EQ(s.check(3, milliseconds(120), {32, 24}), FrameScreen::Verdict::WrongSize);
    EXPECT_EQ(s.check(4, milliseconds(160), {32, 24}), FrameScreen::Verdict::WrongSize);
    EXPECT_EQ(s.check(5, milliseconds(200), {32, 24}), FrameScreen::Verdict::Resized);
    EXPECT_EQ(s.size(), cv::Size(32, 24));
    EXPECT_EQ(s.check(6, milliseconds(240), {32, 24}), FrameScreen::Verdict::Accept);
    // Runs of another size that are broken up do not add up.
    EXPECT_EQ(s.check(7, milliseconds(280), {64, 48}), FrameScreen::Verdict::WrongSize);
    EXPECT_EQ(s.check(8, milliseconds(320), {32, 24}), FrameScreen::Verdict::Accept);
    EXPECT_EQ(s.check(9, milliseconds(360), {64, 48}), FrameScreen::Verdict::WrongSize);
    EXPECT_EQ(s.check(10, milliseconds(400), {64, 48}), FrameScreen::Verdict::WrongSize);
    EXPECT_EQ(s.check(11, milliseconds(440), {32, 24}), FrameScreen::Verdict::Accept);
}

TEST(FrameScreen, ACorruptFirstFrameCostsTheFramesOfTheSettling) {
    FrameScreen s;
    EXPECT_EQ(s.check(0, milliseconds(0), {32, 24}), FrameScreen::Verdict::Accept);  // unknowable
    EXPECT_EQ(s.check(1, milliseconds(40), {64, 48}), FrameScreen::Verdict::WrongSize);
    EXPECT_EQ(s.check(2, milliseconds(80), {64, 48}), FrameScreen::Verdict::WrongSize);
    EXPECT_EQ(s.check(3, milliseconds(120), {64, 48}), FrameScreen::Verdict::Resized);
    EXPECT_EQ(s.size(), cv::Size(64, 48));
}

TEST(StateMachine, WaitingCalibratingDrivingLostWaiting) {
    StateMachine m(0.5);
    EXPECT_EQ(m.state(), DeviceState::Starting);
    auto f = m.onFrame(noFace(), 0.0);
    EXPECT_EQ(m.state(), DeviceState::Waiting);
    EXPECT_EQ(f[0], 0.0);
    m.onFrame(faceWith(false, track::CalibrationPhase::Collecting), 0.1);
    EXPECT_EQ(m.state(), DeviceState::Calibrating);
    f = m.onFrame(faceWith(true, track::CalibrationPhase::Provisional, 200), 1.0);
    EXPECT_EQ(m.state(), DeviceState::Driving);
    EXPECT_EQ(f[3], 200.0);
    // A poor frame while driving holds the expression.
    track::TrackResult poor = faceWith(false, track::CalibrationPhase::Final);
    poor.state = track::TrackState::Uncertain;
    f = m.onFrame(poor, 1.04);
    EXPECT_EQ(m.state(), DeviceState::Driving);
    EXPECT_EQ(f[3], 200.0);
    // Lost: eases over 0.5 s, monotonically, without a snap.
    f = m.onFrame(noFace(), 2.0);
    EXPECT_EQ(m.state(), DeviceState::FaceLost);
    EXPECT_NEAR(f[3], 200.0, 1e-9);
    double previous = f[3];
    for (double t = 2.04; t < 2.5; t += 0.04) {
        f = m.onFrame(noFace(), t);
        EXPECT_LE(f[3], previous);
        EXPECT_GT(previous - f[3], 0.0);
        EXPECT_LT(previous - f[3], 200.0 * 0.04 / 0.5 * 1.6);  // smoothstep's slope is at most 1.5
        previous = f[3];
    }
    f = m.onFrame(noFace(), 2.6);
    EXPECT_EQ(m.state(), DeviceState::Waiting);
    EXPECT_EQ(f[3], 0.0);
}

TEST(StateMachine, HalfwayIsHalf) {
    FapEaser e(0.5);
    mpeg4::FapVector from{};
    from.fill(100.0);
    e.start(from, 10.0);
    EXPECT_DOUBLE_EQ(e.at(10.0)[0], 100.0);
    EXPECT_NEAR(e.at(10.25)[0], 50.0, 1e-9);
    EXPECT_DOUBLE_EQ(e.at(10.5)[0], 0.0);
    EXPECT_TRUE(e.done(10.5));
    EXPECT_FALSE(e.done(10.4));
}

TEST(StateMachine, SourceLostEasesAndDrivingResumes) {
    StateMachine m(0.5);
    m.onFrame(faceWith(true, track::CalibrationPhase::Final, 300), 0.0);
    auto f = m.onSourceLost(1.0);
    EXPECT_EQ(m.state(), DeviceState::SourceLost);
    EXPECT_NEAR(f[0], 300.0, 1e-9);
    EXPECT_NEAR(m.idle(1.25)[0], 150.0, 1e-9);
    EXPECT_EQ(m.idle(2.0)[0], 0.0);
    f = m.onFrame(faceWith(true, track::CalibrationPhase::Final, 120), 3.0);
    EXPECT_EQ(m.state(), DeviceState::Driving);
    EXPECT_EQ(f[0], 120.0);
}

TEST(StateMachine, ReturningVisitorIsCalibratingWhileTheLossEases) {
    StateMachine m(0.5);
    m.onFrame(faceWith(true, track::CalibrationPhase::Final, 100), 0.0);
    m.onFrame(noFace(), 1.0);
    EXPECT_EQ(m.state(), DeviceState::FaceLost);
    auto f = m.onFrame(faceWith(false, track::CalibrationPhase::Identifying), 1.25);
    EXPECT_EQ(m.state(), DeviceState::Calibrating);
    EXPECT_NEAR(f[0], 50.0, 1e-9);  // still easing: no snap
}

TEST(Metrics, PrometheusTextHasTheCountersAndTheState) {
    Metrics m;
    m.framesCaptured = 12;
    m.setState(DeviceState::Driving);
    m.addTiming(Stage::Track, 0.004);
    m.addTiming(Stage::Track, 0.006);
    const std::string t = m.prometheus();
    EXPECT_NE(t.find("# TYPE ftd_frames_captured_total counter\nftd_frames_captured_total 12\n"),
              std::string::npos);
    EXPECT_NE(t.find("ftd_state{state=\"driving\"} 1\n"), std::string::npos);
    EXPECT_NE(t.find("ftd_state{state=\"waiting\"} 0\n"), std::string::npos);
    EXPECT_NE(t.find("ftd_stage_seconds_count{stage=\"track\"} 2\n"), std::string::npos);
    EXPECT_NE(t.find("ftd_stage_seconds_max{stage=\"track\"} 0.006\n"), std::string::npos);
    // The histogram's buckets are cumulative, as Prometheus reads them.
    EXPECT_NE(t.find("ftd_stage_seconds_bucket{stage=\"track\",le=\"0.005\"} 1\n"), std::string::npos);
    EXPECT_NE(t.find("ftd_stage_seconds_bucket{stage=\"track\",le=\"0.01\"} 2\n"), std::string::npos);
    EXPECT_NE(t.find("ftd_stage_seconds_bucket{stage=\"track\",le=\"+Inf\"} 2\n"), std::string::npos);
    EXPECT_NE(t.find("ftd_stage_seconds_bucket{stage=\"render\",le=\"+Inf\"} 0\n"), std::string::npos);
    // Every sample line is "name[{labels}] value", ours or the standard process_* ones.
    std::istringstream lines(t);
    for (std::string line; std::getline(lines, line);) {
        if (line.empty() || line[0] == '#') continue;
        EXPECT_TRUE(line.rfind("ftd_", 0) == 0 || line.rfind("process_", 0) == 0) << line;
        EXPECT_NE(line.find(' '), std::string::npos) << line;
    }
    const std::string j = m.statusJson();
    EXPECT_NE(j.find("\"state\":\"driving\""), std::string::npos);
    EXPECT_NE(j.find("\"open_jaw\""), std::string::npos);
}

TEST(Metrics, FpsIsFramesOverTheLastWindowNotAnAverageOfIntervals) {
    Metrics m;
    EXPECT_EQ(m.outputFps(0.0), 0.0);
    // 25 frames a second, but unevenly: 10 ms and 70 ms apart in turn. The mean of 1/interval
    // over these is (100 + 14.3) / 2 = 57 per second; the frames really come at 25 per second.
    double t = 0.0;
    for (int i = 0; i < 100; ++i) {
        m.tickOutput(t);
        t += i % 2 == 0 ? 0.010 : 0.070;
    }
    const double last = t - 0.070;  // the time of the 100th frame
    EXPECT_NEAR(m.outputFps(last), 25.0, 0.6);
    // The first second: 25 frames 40 ms apart read 25 per second, not 25 per 0.96 s.
    Metrics early;
    for (int i = 0; i < 25; ++i) early.tickOutput(i * 0.04);
    EXPECT_NEAR(early.outputFps(0.96), 25.0, 1e-9);
    // Frames stop: the rate falls with the window and is 0 once a window has passed.
    EXPECT_NEAR(m.outputFps(last + 1.0), 12.5, 0.6);
    EXPECT_EQ(m.outputFps(last + Metrics::kFpsWindowSeconds + 0.01), 0.0);
}

TEST(Metrics, StatusJsonSaysWhatTheDeviceRuns) {
    Metrics m;
    m.setAbout({{"source", "replay:a.mp4"}, {"target", "mona.png"}});
    const std::string j = m.statusJson();
    EXPECT_NE(j.find("\"source\":\"replay:a.mp4\""), std::string::npos) << j;
    EXPECT_NE(j.find("\"target\":\"mona.png\""), std::string::npos) << j;
    EXPECT_NE(j.find("\"uptime_s\":"), std::string::npos) << j;
}

TEST(Metrics, ProcessMetricsAsPrometheusClientsExportThem) {
    Metrics m;
    const std::string t = m.prometheus();
    for (const char *name : {"process_cpu_seconds_total ", "process_resident_memory_bytes ", "process_threads ",
                             "process_start_time_seconds ", "process_open_fds "}) {
        const auto at = t.find(std::string("\n") + name);
        ASSERT_NE(at, std::string::npos) << name;
        const double v = std::stod(t.substr(at + 1 + std::strlen(name)));
        EXPECT_GT(v, 0) << name;
    }
    // The resident size is this test's own, within reason (1 MB .. 10 GB).
    const std::string key = "\nprocess_resident_memory_bytes ";
    const double rss = std::stod(t.substr(t.find(key) + key.size()));
    EXPECT_GT(rss, 1e6);
    EXPECT_LT(rss, 1e10);
}

TEST(Metrics, TheVersionIsInBuildInfoAndStatus) {
    // The one version of project(VERSION), as every program's --version prints it.
    Metrics m;
    const std::string v = FTD_PROJECT_VERSION;
    EXPECT_NE(m.prometheus().find("# TYPE ftd_build_info gauge\nftd_build_info{version=\"" + v + "\"} 1\n"),
              std::string::npos);
    EXPECT_NE(m.statusJson().find("\"version\":\"" + v + "\""), std::string::npos);
}

TEST(FapPacket, RoundTripsAndRejectsGarbage) {
    FapPacket p;
    p.sequence = 41;
    p.time = 3.25;
    p.state = "driving";
    for (std::size_t i = 0; i < p.faps.size(); ++i) p.faps[i] = static_cast<double>(i) * 10 - 100;
    const std::string d = encodeFapPacket(p);
    EXPECT_LT(d.size(), 400u);
    auto back = decodeFapPacket(d);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->sequence, 41u);
    EXPECT_DOUBLE_EQ(back->time, 3.25);
    EXPECT_EQ(back->state, "driving");
    EXPECT_EQ(back->faps, p.faps);
    EXPECT_FALSE(decodeFapPacket("hello"));
    EXPECT_FALSE(decodeFapPacket(d.substr(0, d.size() - 3) + " x"));
    EXPECT_FALSE(decodeFapPacket(d + " 5"));
}

// operator>> read "-1" into the unsigned sequence as 2^64-1; such a packet was taken, and the
// real sender was then refused as "older" for a second.
TEST(FapPacket, ASequenceIsDigitsOnly) {
    FapPacket p;
    p.state = "driving";
    p.sequence = 18446744073709551615ull;  // 2^64-1 written as digits is fine
    const std::string max = encodeFapPacket(p);
    ASSERT_TRUE(decodeFapPacket(max));
    EXPECT_EQ(decodeFapPacket(max)->sequence, 18446744073709551615ull);
    std::string body = max.substr(std::string("FTDFAP1 18446744073709551615").size());
    for (const char *bad : {"-1", "+5", "18446744073709551616", "1e3", "0x10", "99999999999999999999999"}) {
        SCOPED_TRACE(bad);
        EXPECT_FALSE(decodeFapPacket(std::string("FTDFAP1 ") + bad + body));
    }
    EXPECT_TRUE(decodeFapPacket("FTDFAP1 7" + body));
}

TEST(FapSequenceGate, TakesTheNextRefusesOldOnesAndWrapsAround) {
    using namespace std::chrono_literals;
    FapSequenceGate g;
    const auto t = FapSequenceGate::Clock::now();
    EXPECT_TRUE(g.accept(10, t));
    EXPECT_TRUE(g.accept(11, t + 40ms));
    EXPECT_FALSE(g.accept(11, t + 50ms));  // repeated
    EXPECT_FALSE(g.accept(9, t + 60ms));   // reordered
    EXPECT_TRUE(g.accept(15, t + 80ms));   // four lost on the way
    FapSequenceGate w;
    EXPECT_TRUE(w.accept(18446744073709551614ull, t));
    EXPECT_TRUE(w.accept(18446744073709551615ull, t + 40ms));
    EXPECT_TRUE(w.accept(0, t + 80ms));  // 2^64-1 is followed by 0
    EXPECT_TRUE(w.accept(1, t + 120ms));
    EXPECT_FALSE(w.accept(18446744073709551615ull, t + 160ms));  // behind, across the wrap
}

TEST(FapSequenceGate, AJumpIsRefusedWithoutLockingOutTheSender) {
    using namespace std::chrono_literals;
    FapSequenceGate g;
    const auto t = FapSequenceGate::Clock::now();
    ASSERT_TRUE(g.accept(100, t));
    EXPECT_FALSE(g.accept(18446744073709551615ull, t + 10ms));  // what "-1" used to become
    EXPECT_FALSE(g.accept(100 + FapSequenceGate::kMaxJump + 1, t + 20ms));
    EXPECT_TRUE(g.accept(101, t + 40ms));  // the real sender goes on at once
    EXPECT_TRUE(g.accept(101 + FapSequenceGate::kMaxJump, t + 80ms));  // the largest jump taken
    // A sender that restarted (counts from 0) is taken after a second without a packet taken.
    EXPECT_FALSE(g.accept(0, t + 500ms));
    EXPECT_TRUE(g.accept(0, t + 80ms + 1s));
    EXPECT_TRUE(g.accept(1, t + 120ms + 1s));
}

TEST(FapPacket, UdpOnLoopback) {
    auto rx = UdpFapReceiver::open(0);
    ASSERT_TRUE(rx) << rx.error().message;
    auto tx = UdpFapSender::open("127.0.0.1:" + std::to_string(rx->port()));
    ASSERT_TRUE(tx) << tx.error().message;
    FapPacket p;
    p.sequence = 7;
    p.state = "waiting";
    p.faps[2] = 250;
    ASSERT_TRUE(tx->send(p));
    auto got = rx->receive(2000);
    ASSERT_TRUE(got);
    EXPECT_EQ(got->sequence, 7u);
    EXPECT_EQ(got->faps[2], 250.0);
}

TEST(FapRecorder, StreamsFramesAndFinishesTheFileOnClose) {
    const std::string path = ::testing::TempDir() + "rec.fap";
    const std::string part = path + ".part";
    std::remove(path.c_str());
    auto r = FapRecorder::open(path, 25);
    ASSERT_TRUE(r) << r.error().message;
    mpeg4::FapVector f{};
    f[0] = 120;
    for (int i = 0; i < 100; ++i) r->add(i % 2 ? nullptr : &f);
    // The frames are on disk as they come, not held in memory; the path itself is not there yet.
    EXPECT_FALSE(std::ifstream(path).good());
    EXPECT_GT(std::filesystem::file_size(part), 100u * 69u);
    EXPECT_EQ(r->frames(), 100);
    ASSERT_TRUE(r->close());
    EXPECT_FALSE(std::filesystem::exists(part));
    std::ifstream in(path);
    auto seq = mpeg4::readFap(in, path);
    ASSERT_TRUE(seq) << seq.error().message;
    ASSERT_EQ(seq->frames.size(), 100u);
    EXPECT_EQ(seq->fps, 25.0);
    EXPECT_EQ(mpeg4::toFapVector(seq->frames[0])[0], 120.0);
    EXPECT_EQ(seq->frames[1].mask.count(), 0u);
    EXPECT_EQ(seq->frames[99].number, 99);
    ASSERT_TRUE(r->close());  // a second close is a no-op
}

TEST(FapRecorder, WithoutCloseOrFramesLeavesNoFile) {
    const std::string path = ::testing::TempDir() + "rec-abandoned.fap";
    std::remove(path.c_str());
    {
        auto r = FapRecorder::open(path, 25);
        ASSERT_TRUE(r);
        mpeg4::FapVector f{};
        r->add(&f);
    }
    EXPECT_FALSE(std::filesystem::exists(path));
    EXPECT_FALSE(std::filesystem::exists(path + ".part"));
    auto empty = FapRecorder::open(path, 25);
    ASSERT_TRUE(empty);
    ASSERT_TRUE(empty->close());
    EXPECT_FALSE(std::filesystem::exists(path));
    EXPECT_FALSE(std::filesystem::exists(path + ".part"));
}

TEST(FapRecorder, AnUnwritablePathIsNamed) {
    auto r = FapRecorder::open("/nonexistent-dir/rec.fap", 25);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("/nonexistent-dir/rec.fap.part"), std::string::npos)
        << r.error().message;
}

TEST(FapPacket, RefusesUnknownStatesHugeValuesAndBadTimes) {
    FapPacket p;
    p.state = "driving";
    const std::string good = encodeFapPacket(p);
    ASSERT_TRUE(decodeFapPacket(good));
    std::string s = good;
    s.replace(s.find("driving"), 7, "dancing");
    EXPECT_FALSE(decodeFapPacket(s));
    p.faps[4] = kMaxPacketFap;
    EXPECT_TRUE(decodeFapPacket(encodeFapPacket(p)));
    p.faps[4] = kMaxPacketFap + 1;
    EXPECT_FALSE(decodeFapPacket(encodeFapPacket(p)));
    p.faps[4] = 0;
    s = encodeFapPacket(p);
    s.replace(s.find("0.000000"), 8, "nan");
    EXPECT_FALSE(decodeFapPacket(s));
    EXPECT_FALSE(decodeFapPacket(""));
    EXPECT_FALSE(decodeFapPacket(std::string("FTDFAP1 1 0 driving") + std::string(31, '\0')));
}

TEST(UdpEndpoint, ParsesHostPortAndThePortAlone) {
    auto e = parseUdpEndpoint("10.0.0.2:9000");
    ASSERT_TRUE(e);
    EXPECT_EQ(e->host, "10.0.0.2");
    EXPECT_EQ(e->port, 9000);
    EXPECT_FALSE(parseUdpEndpoint("9000"));
    e = parseUdpEndpoint("9000", "127.0.0.1");
    ASSERT_TRUE(e);
    EXPECT_EQ(e->text(), "127.0.0.1:9000");
    for (const char *bad : {"", ":9000", "host:", "host:0", "host:65536", "host:12a", "host:+1",
                            "host:123456", "a b:1"}) {
        SCOPED_TRACE(bad);
        EXPECT_FALSE(parseUdpEndpoint(bad));
    }
    EXPECT_TRUE(parseUdpEndpoint("host:0", {}, true));
    auto u = parseUdpSourceUri("udp:0.0.0.0:7000");
    ASSERT_TRUE(u);
    EXPECT_EQ(u->host, "0.0.0.0");
    EXPECT_EQ(u->port, 7000);
    u = parseUdpSourceUri("udp:7000");
    ASSERT_TRUE(u);
    EXPECT_EQ(u->host, "127.0.0.1");
    EXPECT_TRUE(isUdpSourceUri("udp:1"));
    EXPECT_FALSE(isUdpSourceUri("replay:udp:1"));
    auto bad = parseUdpSourceUri("udp:x:y");
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().message, "source: udp:x:y: expected [HOST:]PORT, got 'x:y'");
}

TEST(FapPacket, TheReceiverSkipsAndCountsWhatIsNotAPacket) {
    auto rx = UdpFapReceiver::open(0);
    ASSERT_TRUE(rx) << rx.error().message;
    const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    ASSERT_GE(fd, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(rx->port()));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    auto sendRaw = [&](const std::string &d) {
        ASSERT_EQ(::sendto(fd, d.data(), d.size(), 0, reinterpret_cast<sockaddr *>(&a), sizeof a),
                  static_cast<ssize_t>(d.size()));
    };
    FapPacket p;
    p.sequence = 3;
    p.state = "driving";
    p.faps[0] = 77;
    const std::string good = encodeFapPacket(p);
    sendRaw("GET / HTTP/1.0\r\n\r\n");
    sendRaw(good + std::string(2000, ' '));  // oversized: truncated by recv, so refused
    sendRaw(good);
    auto got = rx->receive(2000);
    ::close(fd);
    ASSERT_TRUE(got);
    EXPECT_EQ(got->sequence, 3u);
    EXPECT_EQ(got->faps[0], 77.0);
    EXPECT_EQ(rx->ignored(), 2u);
    EXPECT_FALSE(rx->receive(50));
}

TEST(FapPacket, ABusyPortIsNamed) {
    auto first = UdpFapReceiver::open(0);
    ASSERT_TRUE(first);
    auto second = UdpFapReceiver::open(first->port());
    ASSERT_FALSE(second);
    EXPECT_NE(second.error().message.find("udp: bind 127.0.0.1:" + std::to_string(first->port())),
              std::string::npos)
        << second.error().message;
}

TEST(StateMachine, ARemoteSenderIsMirroredAndEasedToRestWhenItGoesQuiet) {
    StateMachine m(0.5);
    mpeg4::FapVector f{};
    f[3] = 400;
    EXPECT_EQ(m.onRemote(DeviceState::Starting, {}), mpeg4::FapVector{});
    EXPECT_EQ(m.state(), DeviceState::Waiting);
    EXPECT_EQ(m.onRemote(DeviceState::Driving, f), f);
    EXPECT_EQ(m.state(), DeviceState::Driving);
    f[3] = 200;  // the sender's own ease, half way
    EXPECT_EQ(m.onRemote(DeviceState::FaceLost, f)[3], 200.0);
    EXPECT_EQ(m.state(), DeviceState::FaceLost);
    // The packets stop: from what was shown down to rest, without a jump.
    EXPECT_NEAR(m.onSourceLost(10.0)[3], 200.0, 1e-9);
    EXPECT_EQ(m.state(), DeviceState::SourceLost);
    const double mid = m.idle(10.25)[3];
    EXPECT_GT(mid, 0.0);
    EXPECT_LT(mid, 200.0);
    EXPECT_EQ(m.idle(10.6)[3], 0.0);
    EXPECT_EQ(m.onRemote(DeviceState::Driving, f)[3], 200.0);
    EXPECT_EQ(m.state(), DeviceState::Driving);
}

TEST(DeviceStateNames, RoundTrip) {
    for (DeviceState s : {DeviceState::Starting, DeviceState::Waiting, DeviceState::Calibrating,
                          DeviceState::Driving, DeviceState::FaceLost, DeviceState::SourceLost,
                          DeviceState::Stopping}) {
        EXPECT_EQ(parseDeviceState(toString(s)), s);
    }
    EXPECT_FALSE(parseDeviceState("Driving"));
    EXPECT_FALSE(parseDeviceState(""));
}

}  // namespace
