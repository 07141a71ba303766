// The response gains (core/synth/response.hpp) on exact small cases (label "unit").
#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include "core/mpeg4/faps.hpp"
#include "core/synth/response.hpp"
#include "core/synth/synthesizer.hpp"
#include "tests/support/synthetic_portrait.hpp"

using namespace ftd;
using mpeg4::FapVector;

namespace {

std::size_t at(int fap) {
    return *mpeg4::productFapIndex(fap);
}

TEST(ResponseGains, DefaultIsTheIdentity) {
    const synth::ResponseGains g;
    EXPECT_TRUE(g.identity());
    FapVector f;
    for (std::size_t i = 0; i < f.size(); ++i) f[i] = static_cast<double>(i) - 12.5;
    EXPECT_EQ(g.apply(f), f);
}

// Hand values of the gain from a read share and its standard error (minRead 0.2, maxError 0.2,
// ramps 0.1, gains 1-1.5): no step where a read or its error crosses a bound.
TEST(ResponseGains, TheGainEasesInWithTheReadAndOutWithItsError) {
    EXPECT_DOUBLE_EQ(synth::responseGain(0.5, 0.05), 1.5);     // 1 / 0.5 = 2, bounded
    EXPECT_DOUBLE_EQ(synth::responseGain(0.8, 0.08), 1.25);    // 1 / 0.8
    EXPECT_DOUBLE_EQ(synth::responseGain(1.2, 0.01), 1.0);     // over-read: not toned down
    EXPECT_DOUBLE_EQ(synth::responseGain(0.25, 0.025), 1.25);  // halfway up the read's ramp
    EXPECT_DOUBLE_EQ(synth::responseGain(0.15, 0.001), 1.0);   // under minRead
    EXPECT_DOUBLE_EQ(synth::responseGain(0.5, 0.125), 1.25);   // relative error 0.25: halfway out
    EXPECT_DOUBLE_EQ(synth::responseGain(0.5, 0.2), 1.0);      // relative error 0.4
    EXPECT_DOUBLE_EQ(synth::responseGain(0.0, 0.0), 1.0);
    EXPECT_DOUBLE_EQ(synth::responseGain(-0.3, 0.01), 1.0);
    EXPECT_DOUBLE_EQ(synth::responseGain(std::nan(""), 0.01), 1.0);
    // Where the hard bounds stepped from 1.5 to 1: s1's brows read 0.47 +- 0.07, then 0.45 +- 0.1.
    EXPECT_NEAR(synth::responseGain(0.45, 0.090) - synth::responseGain(0.45, 0.0905), 0, 0.01);
    EXPECT_NEAR(synth::responseGain(0.2, 0.01) - synth::responseGain(0.2005, 0.01), 0, 0.01);
    EXPECT_GT(synth::responseGain(0.47, 0.07), synth::responseGain(0.45, 0.10));
    EXPECT_GT(synth::responseGain(0.45, 0.10), 1.3);
}

TEST(ResponseGains, EachGroupScalesItsOwnFapsAndNoOther) {
    synth::ResponseGains g;
    g.gain[static_cast<std::size_t>(synth::ResponseGroup::Brows)] = 1.5;
    g.gain[static_cast<std::size_t>(synth::ResponseGroup::MouthWidth)] = 1.25;
    g.gain[static_cast<std::size_t>(synth::ResponseGroup::MouthCorners)] = 0.8;
    g.gain[static_cast<std::size_t>(synth::ResponseGroup::LipsApart)] = 1.1;
    g.gain[static_cast<std::size_t>(synth::ResponseGroup::Jaw)] = 1.2;
    g.gain[static_cast<std::size_t>(synth::ResponseGroup::LidsRaised)] = 1.4;
    EXPECT_FALSE(g.identity());
    FapVector f;
    f.fill(100);
    f[at(54)] = -40;  // a narrowing corner is scaled alike
    const FapVector out = g.apply(f);
    for (int fap : {31, 32, 33, 34, 35, 36}) EXPECT_DOUBLE_EQ(out[at(fap)], 150) << fap;
    EXPECT_DOUBLE_EQ(out[at(53)], 125);
    EXPECT_DOUBLE_EQ(out[at(54)], -50);
    for (int fap : {59, 60}) EXPECT_DOUBLE_EQ(out[at(fap)], 80) << fap;
    for (int fap : {4, 5, 51, 52, 55, 56, 57, 58}) EXPECT_DOUBLE_EQ(out[at(fap)], 110) << fap;
    EXPECT_DOUBLE_EQ(out[at(3)], 120);
    // Untouched: the closing lids (IRISD: a blink shuts any eye), the lower lids, the brows'
    // squeeze, the jaw's shift, the chin, the nose.
    for (int fap : {19, 20, 21, 22, 37, 38, 15, 18, 61, 62, 63, 64})
        EXPECT_DOUBLE_EQ(out[at(fap)], 100) << fap;
    // The upper lids raised above their rest are scaled; the lower lids lowered are not.
    FapVector wide{};
    wide[at(19)] = -200, wide[at(20)] = -150, wide[at(21)] = -100, wide[at(22)] = -50;
    const FapVector w = g.apply(wide);
    EXPECT_DOUBLE_EQ(w[at(19)], -280);
    EXPECT_DOUBLE_EQ(w[at(20)], -210);
    EXPECT_DOUBLE_EQ(w[at(21)], -100);
    EXPECT_DOUBLE_EQ(w[at(22)], -50);
}

TEST(ResponseGains, AnOpenMouthsNarrowingAndDroppingCornersAreNotAmplified) {
    synth::ResponseGains g;
    g.gain[static_cast<std::size_t>(synth::ResponseGroup::MouthWidth)] = 1.5;
    g.gain[static_cast<std::size_t>(synth::ResponseGroup::MouthCorners)] = 1.4;
    g.gain[static_cast<std::size_t>(synth::ResponseGroup::LipsApart)] = 1.2;
    g.gain[static_cast<std::size_t>(synth::ResponseGroup::Brows)] = 1.3;
    // The inner lips part by `mns` MNS beyond the rest: the upper one up by a quarter of it,
    // the lower one down by three quarters (FAP 4 positive down, FAP 5 positive up).
    auto parted = [](double mns) {
        FapVector f{};
        f[at(4)] = -0.25 * mns * 1024, f[at(5)] = -0.75 * mns * 1024;
        f[at(53)] = f[at(54)] = -100;  // narrowed
        f[at(59)] = f[at(60)] = -200;  // corners down
        f[at(31)] = 100;
        return f;
    };
    EXPECT_DOUBLE_EQ(synth::mouthOpenShare(parted(0)), 0);
    EXPECT_DOUBLE_EQ(synth::mouthOpenShare(parted(synth::kGainFadeFrom)), 0);
    EXPECT_NEAR(synth::mouthOpenShare(parted(0.5 * (synth::kGainFadeFrom + synth::kGainFadeTo))), 0.5, 1e-12);
    EXPECT_DOUBLE_EQ(synth::mouthOpenShare(parted(synth::kGainFadeTo)), 1);
    EXPECT_DOUBLE_EQ(synth::mouthOpenShare(parted(2)), 1);
    // A closing mouth (both lips pressed beyond the rest) is a closed one.
    FapVector pressed{};
    pressed[at(4)] = 300, pressed[at(5)] = 300;
    EXPECT_DOUBLE_EQ(synth::mouthOpenShare(pressed), 0);

    const double mid = 0.5 * (synth::kGainFadeFrom + synth::kGainFadeTo);
    for (const auto &[mns, width, corners] :
         {std::tuple{0.0, 1.5, 1.4}, std::tuple{mid, 1.25, 1.2}, std::tuple{1.0, 1.0, 1.0}}) {
        const FapVector f = parted(mns), out = g.apply(f);
        for (int fap : {53, 54}) EXPECT_NEAR(out[at(fap)], width * f[at(fap)], 1e-9) << mns << " " << fap;
        for (int fap : {59, 60}) EXPECT_NEAR(out[at(fap)], corners * f[at(fap)], 1e-9) << mns << " " << fap;
        // The lips' own gain and every other group's stay whatever the opening.
        for (int fap : {4, 5}) EXPECT_NEAR(out[at(fap)], 1.2 * f[at(fap)], 1e-9) << mns << " " << fap;
        EXPECT_NEAR(out[at(31)], 130, 1e-9) << mns;
        // A smile, open or not: the mouth widened and its corners up keep their whole gains.
        FapVector smile = f;
        smile[at(53)] = smile[at(54)] = 100;
        smile[at(59)] = smile[at(60)] = 200;
        const FapVector s = g.apply(smile);
        for (int fap : {53, 54}) EXPECT_NEAR(s[at(fap)], 150, 1e-9) << mns << " " << fap;
        for (int fap : {59, 60}) EXPECT_NEAR(s[at(fap)], 280, 1e-9) << mns << " " << fap;
    }
}

TEST(ResponseGains, TheCornersGainIsForTheirMovementAgainstTheLipsMiddles) {
    synth::ResponseGains g;
    g.gain[static_cast<std::size_t>(synth::ResponseGroup::MouthCorners)] = 1.5;
    // A pout with the jaw a little down, closed (d18's frame 27, rounded): the outer lips'
    // middles 0.15 and 0.35 MNS down, the corners 0.35 down.
    FapVector pout{};
    pout[at(51)] = 150, pout[at(52)] = -350;
    pout[at(59)] = pout[at(60)] = -350;
    EXPECT_DOUBLE_EQ(synth::mouthCarried(pout), -250);
    const FapVector out = g.apply(pout);
    // The mouth carried down by 250, the corners' own 100 down beyond it times 1.5.
    for (int fap : {59, 60}) EXPECT_DOUBLE_EQ(out[at(fap)], -250 - 150) << fap;
    for (int fap : {51, 52}) EXPECT_DOUBLE_EQ(out[at(fap)], pout[at(fap)]) << fap;
    // A smile with the lips' middles still: the whole rise is the corners' own.
    FapVector smile{};
    smile[at(59)] = smile[at(60)] = 200;
    EXPECT_DOUBLE_EQ(g.apply(smile)[at(59)], 300);
    // Lips' middles moving apart (an opening) carry nothing: the mean of up and down is 0.
    FapVector apart{};
    apart[at(51)] = -100, apart[at(52)] = -100;
    EXPECT_DOUBLE_EQ(synth::mouthCarried(apart), 0);
    // On a wide-open mouth the reference fades with the gains: the corners as asked.
    FapVector yawn = pout;
    yawn[at(4)] = -100, yawn[at(5)] = -900;
    EXPECT_DOUBLE_EQ(synth::mouthOpenShare(yawn), 1);
    EXPECT_DOUBLE_EQ(synth::mouthCarried(yawn), 0);
    for (int fap : {59, 60}) EXPECT_DOUBLE_EQ(g.apply(yawn)[at(fap)], -350) << fap;
}

TEST(ResponseGains, TheSynthesizerMovesTheMeshByTheGainAndAsksTheModelWithoutIt) {
    // stretch_l_cornerlip_o (53) of 100 with a mouth-width gain of 1.25 moves the corner 8.3 by
    // 125 MW units; the texture model gets the 100 (the ratio equals the one without the gain).
    const synth::TargetFace t = test::syntheticPortraitTarget();
    const auto model = test::syntheticLinearModel();
    synth::SynthOptions plain;
    plain.transfer =
        synth::TransferOptions::raw(*model);  // the model's ratio as predicted: no gate
    synth::SynthOptions gained = plain;
    gained.response.gain[static_cast<std::size_t>(synth::ResponseGroup::MouthWidth)] = 1.25;
    auto a = synth::Synthesizer::create(model, t, plain);
    auto b = synth::Synthesizer::create(model, t, gained);
    ASSERT_TRUE(a.ok() && b.ok());
    FapVector f{};
    f[at(53)] = 100;
    ASSERT_TRUE(a->render(f).ok());
    ASSERT_TRUE(b->render(f).ok());
    const std::size_t corner = *mpeg4::productIndex({8, 3});
    const Point rest = t.fps.at(8, 3);
    const double mw = t.fapus.mw;
    EXPECT_NEAR(a->lastControl()[corner].x - rest.x, 100 * mw, 1e-9);
    EXPECT_NEAR(b->lastControl()[corner].x - rest.x, 125 * mw, 1e-9);
    EXPECT_NEAR(b->lastControl()[corner].y, rest.y, 1e-9);
    cv::Mat diff;
    cv::absdiff(a->lastRatio(), b->lastRatio(), diff);
    EXPECT_EQ(cv::countNonZero(diff.reshape(1) > 0), 0);
    // (The ratio does move with that FAP: at 125 it differs.)
    f[at(53)] = 125;
    ASSERT_TRUE(a->render(f).ok());
    cv::absdiff(a->lastRatio(), b->lastRatio(), diff);
    EXPECT_GT(cv::countNonZero(diff.reshape(1) > 1e-4), 0);
}

}  // namespace
