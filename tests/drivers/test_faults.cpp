// Fault injection: the spec grammar (good and bad) and every fault, on a replayed clip and a
// ManualClock so that stalls and outages are exact.
#include <gtest/gtest.h>

#include "drivers/faults/faulty_source.hpp"
#include "drivers/replay/replay_source.hpp"
#include "tests/drivers/clip_helpers.hpp"

using namespace ftd;
using namespace ftd::drivers;
using namespace std::chrono_literals;
using ftd::test::frameIdOf;

namespace {

TEST(FaultSpecParse, ReadsEveryItem) {
    auto s = parseFaultSpec(
        " drop=0.1, drop@7,dup=0.25,dup@3,stall=500@120,stall=2s@9,disconnect=300+50f,"
        "disconnect=10+1500ms,corrupt@40,truncate@41,seed=42 ");
    ASSERT_TRUE(s.ok()) << s.error().describe();
    EXPECT_DOUBLE_EQ(s->dropProbability, 0.1);
    EXPECT_EQ(s->dropAt, std::vector<std::int64_t>{7});
    EXPECT_DOUBLE_EQ(s->duplicateProbability, 0.25);
    EXPECT_EQ(s->duplicateAt, std::vector<std::int64_t>{3});
    ASSERT_EQ(s->stalls.size(), 2u);
    EXPECT_EQ(s->stalls[0].duration, 500ms);
    EXPECT_EQ(s->stalls[0].atFrame, 120);
    EXPECT_EQ(s->stalls[1].duration, 2s);
    ASSERT_EQ(s->disconnects.size(), 2u);
    EXPECT_EQ(s->disconnects[0].afterFrames, 300);
    EXPECT_EQ(s->disconnects[0].backAfterFrames, 50);
    EXPECT_EQ(s->disconnects[1].backAfterFrames, -1);
    EXPECT_EQ(s->disconnects[1].backAfter, 1500ms);
    EXPECT_EQ(s->corruptAt, std::vector<std::int64_t>{40});
    EXPECT_EQ(s->truncateAt, std::vector<std::int64_t>{41});
    EXPECT_EQ(s->seed, 42u);
    EXPECT_FALSE(s->empty());
    EXPECT_EQ(s->toString(),
              "drop=0.1,drop@7,dup=0.25,dup@3,stall=500ms@120,stall=2s@9,disconnect=300+50f,"
              "disconnect=10+1500ms,corrupt@40,truncate@41,seed=42");
    auto again = parseFaultSpec(s->toString());
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(again->toString(), s->toString());
}

TEST(FaultSpecParse, EmptyMeansNoFaults) {
    auto s = parseFaultSpec("  ");
    ASSERT_TRUE(s.ok());
    EXPECT_TRUE(s->empty());
    EXPECT_EQ(s->toString(), "");
}

TEST(FaultSpecParse, TheLongestDurationPrintsAndParsesBack) {
    auto s = parseFaultSpec("stall=1000000000ms@1,disconnect=2+1000000000");
    ASSERT_TRUE(s) << s.error().message;
    EXPECT_EQ(s->toString(), "stall=1000000s@1,disconnect=2+1000000s");
    auto again = parseFaultSpec(s->toString());
    ASSERT_TRUE(again) << again.error().message;
    EXPECT_EQ(again->toString(), s->toString());
}

TEST(FaultSpecParse, ErrorsNameTheItemAndThePart) {
    const std::pair<const char *, const char *> cases[] = {
        {"stall=abc@3",
         "faults: 'stall=abc@3': 'stall' expects a duration (500, 500ms or 2s), got 'abc'"},
        // Found by the fault_spec fuzz target: milliseconds had no limit, so toString() wrote
        // "1500000000000s", beyond the seconds' limit, and the spec did not parse back.
        {"stall=1000000001@3",
         "faults: 'stall=1000000001@3': 'stall' expects a duration (500, 500ms or 2s), got "
         "'1000000001'"},
        {"disconnect=300+1500000000000000ms",
         "faults: 'disconnect=300+1500000000000000ms': 'disconnect' expects how long it stays "
         "away (50f, 500ms or 2s), got '1500000000000000ms'"},
        {"stall=1000001s@3",
         "faults: 'stall=1000001s@3': 'stall' expects a duration (500, 500ms or 2s), got "
         "'1000001s'"},
        {"stall=500",
         "faults: 'stall=500': 'stall' needs '@FRAME' after the duration (e.g. stall=500@120)"},
        {"stall=500@x", "faults: 'stall=500@x': 'stall' expects a frame index after '@', got 'x'"},
        {"drop=1.5", "faults: 'drop=1.5': 'drop' expects a probability in [0, 1], got '1.5'"},
        {"drop=abc", "faults: 'drop=abc': 'drop' expects a probability in [0, 1], got 'abc'"},
        {"drop", "faults: 'drop': 'drop' needs '=PROBABILITY' or '@FRAME'"},
        {"dup@-1", "faults: 'dup@-1': 'dup@' expects a frame index, got '-1'"},
        {"disconnect=300",
         "faults: 'disconnect=300': 'disconnect' needs '+BACK' after the frame (e.g. "
         "disconnect=300+50f)"},
        {"disconnect=x+5", "faults: 'disconnect=x+5': 'disconnect' expects a frame index, got 'x'"},
        {"disconnect=3+soon",
         "faults: 'disconnect=3+soon': 'disconnect' expects how long it stays away (50f, 500ms or "
         "2s), got 'soon'"},
        {"disconnect=3+xf",
         "faults: 'disconnect=3+xf': 'disconnect' expects frames before 'f', got 'xf'"},
        {"corrupt=4", "faults: 'corrupt=4': 'corrupt' expects '@FRAME' (e.g. corrupt@40)"},
        {"truncate@z",
         "faults: 'truncate@z': 'truncate' expects '@FRAME' (e.g. truncate@40), got 'z'"},
        {"seed=-3", "faults: 'seed=-3': 'seed' expects '=INTEGER', got '-3'"},
        {"dorp=0.1",
         "faults: 'dorp=0.1': unknown fault 'dorp' (expected drop, dup, stall, disconnect, "
         "corrupt, truncate or seed)"},
        {"drop=0.1,,dup@3", "faults: empty item in 'drop=0.1,,dup@3'"},
    };
    for (const auto &[text, message] : cases) {
        auto s = parseFaultSpec(text);
        ASSERT_FALSE(s.ok()) << text;
        EXPECT_EQ(s.error().code, ErrorCode::InvalidArgument);
        EXPECT_EQ(s.error().message, message);
    }
}

class FaultTest : public ::testing::Test {
  protected:
    test::TempDir tmp;
    std::shared_ptr<ManualClock> clock = std::make_shared<ManualClock>();
    std::string dir;

    void SetUp() override {
        dir = tmp / "frames";
        test::writeImageFolder(dir, 12);
    }

    std::unique_ptr<FaultySource> faulty(const std::string &spec, bool loop = false,
                                         bool realtime = false) {
        auto s = parseFaultSpec(spec);
        EXPECT_TRUE(s.ok()) << s.error().describe();
        auto inner =
            std::make_unique<ReplaySource>(ReplayOptions{dir, loop, realtime, 0, -1, 0}, clock);
        auto f = std::make_unique<FaultySource>(std::move(inner), *s, clock);
        EXPECT_TRUE(f->configure({}).ok());
        EXPECT_TRUE(f->start().ok());
        return f;
    }
};

struct Seen {
    std::uint64_t sequence, dropped;
    int id;
};

std::vector<Seen> take(FrameSource &src, int n) {
    std::vector<Seen> out;
    for (int i = 0; i < n; ++i) {
        auto f = src.nextFrame(1s);
        if (!f.ok()) break;
        out.push_back({f->sequence(), f->dropped(), frameIdOf(*f->bgr())});
    }
    return out;
}

TEST_F(FaultTest, NoFaultsPassesFramesThrough) {
    auto src = faulty("");
    const auto seen = take(*src, 20);
    ASSERT_EQ(seen.size(), 12u);
    for (std::size_t k = 0; k < seen.size(); ++k) {
        EXPECT_EQ(seen[k].sequence, k);
        EXPECT_EQ(seen[k].dropped, 0u);
    }
    EXPECT_TRUE(src->endOfStream());
    EXPECT_EQ(src->name(), "replay:" + dir + " [faults: ]");
}

TEST_F(FaultTest, DropAtLosesThoseFramesAndTheNextOneCountsThem) {
    auto src = faulty("drop@2,drop@3,drop@7");
    const auto seen = take(*src, 20);
    std::vector<std::uint64_t> seqs;
    for (const auto &s : seen) seqs.push_back(s.sequence);
    EXPECT_EQ(seqs, (std::vector<std::uint64_t>{0, 1, 4, 5, 6, 8, 9, 10, 11}));
    EXPECT_EQ(seen[2].dropped, 2u);
    EXPECT_EQ(seen[2].id, 4);
    EXPECT_EQ(seen[5].dropped, 1u);
    EXPECT_EQ(seen[6].dropped, 0u);
}

TEST_F(FaultTest, DropProbabilityIsSeededAndRoughlyRight) {
    auto run = [&](const std::string &spec) {
        auto src = faulty(spec, /*loop=*/true);
        std::vector<std::uint64_t> seqs;
        std::uint64_t dropped = 0;
        for (int i = 0; i < 400; ++i) {
            auto f = src->nextFrame(1s);
            EXPECT_TRUE(f.ok());
            seqs.push_back(f->sequence());
            dropped += f->dropped();
        }
        // Every lost frame shows: the last sequence number is frames seen plus frames dropped.
        EXPECT_EQ(seqs.back() + 1, 400 + dropped);
        return std::make_pair(seqs, dropped);
    };
    const auto a = run("drop=0.5,seed=7");
    const auto b = run("drop=0.5,seed=7");
    const auto c = run("drop=0.5,seed=8");
    EXPECT_EQ(a.first, b.first);  // the same seed, the same frames lost
    EXPECT_NE(a.first, c.first);
    const double rate = static_cast<double>(a.second) / static_cast<double>(400 + a.second);
    EXPECT_GT(rate, 0.4);
    EXPECT_LT(rate, 0.6);
    EXPECT_EQ(run("drop=0").second, 0u);
}

TEST_F(FaultTest, DroppingEveryFrameTimesOut) {
    auto src = faulty("drop=1", /*loop=*/true);
    auto r = src->nextFrame(100ms);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Timeout);
    EXPECT_EQ(r.error().message, "faults: every frame within 100 ms was dropped");
}

TEST_F(FaultTest, DupDeliversAFrameTwice) {
    auto src = faulty("dup@3");
    std::vector<Frame> frames;
    for (int i = 0; i < 6; ++i) {
        auto f = src->nextFrame(1s);
        ASSERT_TRUE(f.ok());
        frames.push_back(std::move(*f));
    }
    std::vector<std::uint64_t> seqs;
    for (const auto &f : frames) seqs.push_back(f.sequence());
    EXPECT_EQ(seqs, (std::vector<std::uint64_t>{0, 1, 2, 3, 3, 4}));
    EXPECT_EQ(frames[4].timestamp(), frames[3].timestamp());
    EXPECT_EQ(frames[4].dropped(), 0u);
    EXPECT_EQ(frameIdOf(*frames[4].bgr()), 3);
    EXPECT_NE(frames[4].data(), frames[3].data());  // a copy, not the same buffer twice

    auto every = faulty("dup=1");
    const auto seen = take(*every, 6);
    ASSERT_EQ(seen.size(), 6u);
    EXPECT_EQ(seen[0].sequence, 0u);
    EXPECT_EQ(seen[1].sequence, 0u);
    EXPECT_EQ(seen[2].sequence, 1u);
    EXPECT_EQ(seen[3].sequence, 1u);
}

TEST_F(FaultTest, StallTimesOutUntilItIsOverOnTheClock) {
    auto src = faulty("stall=500@3");
    const auto t0 = clock->now();
    ASSERT_EQ(take(*src, 3).size(), 3u);
    EXPECT_EQ(clock->now(), t0);
    auto r = src->nextFrame(100ms);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Timeout);
    EXPECT_EQ(r.error().message, "faults: stalled for another 400 ms (stall=500ms@3)");
    EXPECT_EQ(clock->now(), t0 + 100ms);
    auto f = src->nextFrame(1s);  // reaches past the stall: waits it out, then delivers
    ASSERT_TRUE(f.ok()) << f.error().describe();
    EXPECT_EQ(f->sequence(), 3u);
    EXPECT_EQ(clock->now(), t0 + 500ms);
    auto g = src->nextFrame(1s);
    ASSERT_TRUE(g.ok());
    EXPECT_EQ(clock->now(), t0 + 500ms);  // the stall fires once
}

TEST_F(FaultTest, StallOnARealTimeSourceLosesTheFramesItCovers) {
    auto src = faulty("stall=200@2", false, /*realtime=*/true);  // 25 fps
    ASSERT_EQ(take(*src, 2).size(), 2u);                         // frames 0 and 1, at 0 and 40 ms
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->sequence(), 6u);  // at 40 + 200 ms, frame 6 is current
    EXPECT_EQ(f->dropped(), 4u);
}

TEST_F(FaultTest, DisconnectUnplugsAndComesBackLater) {
    auto src = faulty("disconnect=4+200ms");
    const auto seen = take(*src, 10);
    ASSERT_EQ(seen.size(), 4u);
    auto gone = src->nextFrame(1s);
    ASSERT_FALSE(gone.ok());
    EXPECT_EQ(gone.error().code, ErrorCode::Disconnected);
    EXPECT_EQ(gone.error().message,
              "faults: simulated unplug (disconnect=4+200ms); stop() and start() to reconnect");
    src->stop();
    auto early = src->start();
    ASSERT_FALSE(early.ok());
    EXPECT_EQ(early.error().code, ErrorCode::Disconnected);
    EXPECT_EQ(early.error().message, "faults: still unplugged for 200 ms (disconnect=4+200ms)");
    clock->advance(150ms);
    EXPECT_EQ(src->start().error().message,
              "faults: still unplugged for 50 ms (disconnect=4+200ms)");
    clock->advance(50ms);
    auto back = src->start();
    ASSERT_TRUE(back.ok()) << back.error().describe();
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->sequence(), 4u);          // as-fast-as-possible replay resumes where it was
    EXPECT_EQ(take(*src, 20).size(), 7u);  // and the outage happens once
}

TEST_F(FaultTest, DisconnectForFramePeriodsUsesTheNegotiatedRate) {
    auto src = faulty("disconnect=2+10f");  // 25 fps: 10 frames are 400 ms
    ASSERT_EQ(take(*src, 5).size(), 2u);
    src->stop();
    clock->advance(399ms);
    EXPECT_FALSE(src->start().ok());
    clock->advance(1ms);
    EXPECT_TRUE(src->start().ok());
}

TEST_F(FaultTest, DisconnectOnARealTimeSourceSkipsTheOutage) {
    auto src = faulty("disconnect=2+400ms", false, /*realtime=*/true);
    ASSERT_EQ(take(*src, 5).size(), 2u);  // frames 0 and 1 (0 and 40 ms)
    src->stop();
    clock->advance(400ms);
    ASSERT_TRUE(src->start().ok());
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->sequence(), 11u);  // 440 ms: the clip ran on while unplugged
}

TEST_F(FaultTest, CorruptDeliversAFrameOfTheWrongSize) {
    auto src = faulty("corrupt@1");
    auto a = src->nextFrame(1s);
    auto b = src->nextFrame(1s);
    auto c = src->nextFrame(1s);
    ASSERT_TRUE(a.ok() && b.ok() && c.ok());
    EXPECT_EQ(a->size(), cv::Size(64, 48));
    EXPECT_EQ(b->size(), cv::Size(32, 24));
    EXPECT_EQ(b->sequence(), 1u);
    EXPECT_EQ(b->bgr()->size(), cv::Size(32, 24));
    EXPECT_EQ(c->size(), cv::Size(64, 48));
}

TEST_F(FaultTest, TruncateDeliversAFrameWhoseConversionFails) {
    auto src = faulty("truncate@0");
    auto f = src->nextFrame(1s);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->size(), cv::Size(64, 48));
    EXPECT_EQ(f->info().bytesUsed, 64u * 48 * 3 / 2);
    auto bgr = f->bgr();
    ASSERT_FALSE(bgr.ok());
    EXPECT_EQ(bgr.error().code, ErrorCode::ParseError);
    EXPECT_EQ(bgr.error().message, "BGR24 64x48 frame: has 4608 bytes, needs 9216");
    EXPECT_TRUE(src->nextFrame(1s)->bgr().ok());
}

TEST_F(FaultTest, InnerErrorsPassThrough) {
    auto s = parseFaultSpec("drop@1");
    auto inner = std::make_unique<ReplaySource>(
        ReplayOptions{tmp / "missing", false, false, 0, -1, 0}, clock);
    FaultySource src(std::move(inner), *s, clock);
    auto r = src.configure({});
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::NotFound);
    EXPECT_EQ(src.nextFrame(1s).error().code, ErrorCode::InvalidArgument);
}

}  // namespace
