#include <gtest/gtest.h>

#include <random>
#include <sstream>

#include "core/mpeg4/fap_file.hpp"

using namespace ftd;
using namespace ftd::mpeg4;

namespace {

std::string mask(std::initializer_list<int> ids) {
    std::string s;
    for (int id = 1; id <= 68; ++id) {
        bool on = false;
        for (int x : ids) on = on || x == id;
        s += (id > 1 ? " " : "") + std::string(on ? "1" : "0");
    }
    return s;
}

std::string errorOf(const std::string &text) {
    auto r = parseFap(text, "t.fap");
    EXPECT_FALSE(r.ok()) << "accepted:\n" << text;
    return r.ok() ? "" : r.error().message;
}

}  // namespace

TEST(FapFile, ReadsVersion21WithCommentsAndHighLevelFaps) {
    const std::string text = "# made by hand\n2.1 smile 25 2\n" + mask({1, 2, 3, 50}) +
                             "\n0 1 2 3 4  5 10 0 0 1 1  -12 300\n# between frames\n" +
                             mask({3}) + "\n1 45\n";
    auto r = parseFap(text, "t.fap");
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->version, "2.1");
    EXPECT_EQ(r->name, "smile");
    EXPECT_EQ(r->fps, 25);
    ASSERT_EQ(r->frames.size(), 2u);
    EXPECT_EQ(r->frames[0].viseme, (std::array<int, 4>{1, 2, 3, 4}));
    EXPECT_EQ(r->frames[0].expression, (std::array<int, 6>{5, 10, 0, 0, 1, 1}));
    EXPECT_EQ(r->frames[0].values[2], -12);
    EXPECT_EQ(r->frames[0].values[49], 300);
    EXPECT_EQ(r->frames[1].number, 1);
    EXPECT_EQ(r->frames[1].values[2], 45);
}

TEST(FapFile, ReadsVersion20AndCrLf) {
    auto r = parseFap("2.0 old 30 1\r\n" + mask({19}) + "\r\n7 -3\r\n", "t.fap");
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->version, "2.0");
    EXPECT_EQ(r->frames[0].values[18], -3);
}

TEST(FapFile, RoundTripIsExact) {
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> v(-2000, 2000), bit(0, 1);
    FapSequence s;
    s.name = "random";
    s.fps = 29.97;
    for (int f = 0; f < 50; ++f) {
        FapFrame fr;
        fr.number = f;
        for (std::size_t i = 0; i < 68; ++i) {
            if (bit(rng)) fr.mask.set(i);
        }
        for (int &x : fr.viseme) x = fr.mask[0] ? v(rng) : 0;
        for (int &x : fr.expression) x = fr.mask[1] ? v(rng) : 0;
        for (std::size_t i = 2; i < 68; ++i) fr.values[i] = fr.mask[i] ? v(rng) : 0;
        s.frames.push_back(fr);
    }
    std::ostringstream out;
    writeFap(out, s);
    auto back = parseFap(out.str(), "rt.fap");
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(*back, s);
    std::ostringstream again;
    writeFap(again, *back);
    EXPECT_EQ(again.str(), out.str());
}

TEST(FapFile, AHeaderWrittenWideForRewritingReadsBack) {
    FapSequence seq;
    seq.name = "rec";
    seq.fps = 30;
    FapVector v{};
    v[1] = -12;
    seq.frames = {toFapFrame(0, v), toFapFrame(1, {})};
    std::ostringstream out;
    writeFapHeader(out, seq, 2, 8);
    for (const FapFrame &f : seq.frames) writeFapFrame(out, f);
    EXPECT_EQ(out.str().substr(0, out.str().find('\n')), "2.1 rec 30 00000002");
    auto back = parseFap(out.str(), "wide");
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(*back, seq);
    std::ostringstream whole;
    writeFap(whole, seq);
    EXPECT_EQ(whole.str().substr(whole.str().find('\n')), out.str().substr(out.str().find('\n')));
}

TEST(FapFile, ProductVectorsRoundTripThroughFrames) {
    FapVector v{};
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = double(i) * 10.4 - 100;
    const double roll = 1234.6;
    const FapFrame f = toFapFrame(3, v, &roll);
    EXPECT_TRUE(f.mask.test(49));
    EXPECT_EQ(f.values[49], 1235);
    const FapVector back = toFapVector(f);
    for (std::size_t i = 0; i < v.size(); ++i) EXPECT_EQ(back[i], std::lround(v[i]));
}

TEST(FapFile, MalformedInputGivesLineAndReason) {
    const std::string head = "2.1 x 25 1\n";
    // Empty file.
    EXPECT_NE(errorOf("").find("empty"), std::string::npos);
    EXPECT_NE(errorOf("# only a comment\n\n").find("empty"), std::string::npos);
    // Truncated: the data line is missing, or cut short.
    EXPECT_NE(errorOf(head + mask({3})).find("t.fap:2: file ends"), std::string::npos);
    EXPECT_NE(errorOf(head + mask({3, 4}) + "\n0 5\n").find("t.fap:3: data line has 2"),
              std::string::npos);
    EXPECT_NE(errorOf(head + "0 1 0\n").find("t.fap:2: mask line must have 68"), std::string::npos);
    // Wrong value count: FAP 2 takes 6 values.
    EXPECT_NE(errorOf(head + mask({2}) + "\n0 1 2 3 4\n").find("asks for 1 frame number + 6"),
              std::string::npos);
    // Bad mask value.
    std::string badMask = mask({3});
    badMask[4] = '2';
    EXPECT_NE(errorOf(head + badMask + "\n0 1\n").find("mask value 3 is '2'"), std::string::npos);
    // Text where a number belongs.
    EXPECT_NE(errorOf(head + mask({3}) + "\n0 abc\n").find("FAP 3 is 'abc'"), std::string::npos);
    EXPECT_NE(errorOf(head + mask({3}) + "\n0 1.5\n").find("FAP 3"), std::string::npos);
    EXPECT_NE(errorOf(head + mask({3}) + "\nx 1\n").find("frame number 'x'"), std::string::npos);
    EXPECT_NE(errorOf("2.1 x fast 1\n").find("frame rate 'fast'"), std::string::npos);
    // Absurd or negative frame counts, and counts the file cannot hold.
    EXPECT_NE(errorOf("2.1 x 25 99999999999\n").find("frame count"), std::string::npos);
    EXPECT_NE(errorOf("2.1 x 25 -1\n").find("frame count"), std::string::npos);
    EXPECT_NE(errorOf("2.1 x 25 5000000\n" + mask({3}) + "\n0 1\n").find("more than the file"),
              std::string::npos);
    // Header problems.
    EXPECT_NE(errorOf("3.0 x 25 0\n").find("unsupported version '3.0'"), std::string::npos);
    EXPECT_NE(errorOf("2.1 x 25\n").find("found 3 fields"), std::string::npos);
    // Frames beyond the announced count, and binary garbage.
    EXPECT_NE(errorOf(head + mask({3}) + "\n0 1\n" + mask({3}) + "\n1 1\n").find("unexpected"),
              std::string::npos);
    EXPECT_NE(errorOf(std::string("2.1 x 25 0\n\0\0", 13)).find("NUL"), std::string::npos);
}

TEST(FapFile, RandomBytesNeverCrash) {
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> byte(0, 255), len(0, 400);
    const std::string valid = "2.1 x 25 1\n" + mask({3, 4}) + "\n0 5 6\n";
    for (int i = 0; i < 2000; ++i) {
        std::string s = valid;
        const int edits = 1 + i % 5;
        for (int e = 0; e < edits; ++e) {
            s[static_cast<std::size_t>(len(rng)) % s.size()] = static_cast<char>(byte(rng));
        }
        (void)parseFap(s, "fuzz.fap");  // must return, never crash
    }
}
