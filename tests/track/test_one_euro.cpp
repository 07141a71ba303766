// The One Euro filter on cases computed by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "core/track/one_euro.hpp"

using ftd::track::OneEuroBank;
using ftd::track::OneEuroFilter;
using ftd::track::OneEuroParams;

namespace {
constexpr double kPi = 3.14159265358979323846;
// A cut-off of 1 / (2 pi) Hz has tau = 1 s, so a step of dt = 1 s gives alpha = 1 / (1 + 1) = 0.5.
constexpr double kHalf = 1.0 / (2.0 * kPi);
}  // namespace

TEST(OneEuro, AlphaIsTheFirstOrderLowPassFactor) {
    EXPECT_DOUBLE_EQ(OneEuroFilter::alpha(kHalf, 1.0), 0.5);
    EXPECT_DOUBLE_EQ(OneEuroFilter::alpha(3.0 * kHalf, 1.0), 0.75);  // tau = 1/3
    // 1 Hz at 25 fps: tau = 0.159 s, alpha = 1 / (1 + 0.159 / 0.04) = 0.2009.
    EXPECT_NEAR(OneEuroFilter::alpha(1.0, 0.04), 0.2009, 1e-4);
}

TEST(OneEuro, TheFirstSamplePassesThrough) {
    OneEuroFilter f({kHalf, 0.0, kHalf});
    EXPECT_FALSE(f.initialised());
    EXPECT_DOUBLE_EQ(f.filter(42.0, 3.0), 42.0);
    EXPECT_TRUE(f.initialised());
}

TEST(OneEuro, WithoutBetaItIsAFixedLowPass) {
    OneEuroFilter f({kHalf, 0.0, kHalf});
    EXPECT_DOUBLE_EQ(f.filter(0.0, 0.0), 0.0);
    EXPECT_DOUBLE_EQ(f.filter(10.0, 1.0), 5.0);   // 0 + 0.5 (10 - 0)
    EXPECT_DOUBLE_EQ(f.filter(10.0, 2.0), 7.5);   // 5 + 0.5 (10 - 5)
    EXPECT_DOUBLE_EQ(f.filter(10.0, 3.0), 8.75);
}

TEST(OneEuro, SpeedRaisesTheCutoff) {
    // minCutoff = dCutoff = 1/(2 pi), beta = 1/(5 pi):
    //  t=1: dx = 10, dx_hat = 0 + 0.5 * 10 = 5, fc = 1/(2 pi) + 5/(5 pi) = 3/(2 pi): alpha 0.75,
    //       x = 7.5.
    //  t=2: dx = (10 - 7.5) / 1 = 2.5, dx_hat = 5 + 0.5 (2.5 - 5) = 3.75,
    //       fc = 1/(2 pi) + 3.75/(5 pi) = 2.5/(2 pi): tau = 0.4, alpha = 1/1.4,
    //       x = 7.5 + 2.5 / 1.4 = 9.285714...
    OneEuroFilter f({kHalf, 1.0 / (5.0 * kPi), kHalf});
    EXPECT_DOUBLE_EQ(f.filter(0.0, 0.0), 0.0);
    EXPECT_NEAR(f.filter(10.0, 1.0), 7.5, 1e-12);
    EXPECT_NEAR(f.filter(10.0, 2.0), 7.5 + 2.5 / 1.4, 1e-12);
}

TEST(OneEuro, UsesTheRealTimeStep) {
    // The same cut-off with dt = 3 s: tau = 1, alpha = 1 / (1 + 1/3) = 0.75.
    OneEuroFilter f({kHalf, 0.0, kHalf});
    f.filter(0.0, 0.0);
    EXPECT_DOUBLE_EQ(f.filter(8.0, 3.0), 6.0);
}

TEST(OneEuro, ARepeatedOrBackwardTimestampLeavesTheStateAlone) {
    OneEuroFilter f({kHalf, 0.0, kHalf});
    f.filter(0.0, 0.0);
    EXPECT_DOUBLE_EQ(f.filter(10.0, 1.0), 5.0);
    EXPECT_DOUBLE_EQ(f.filter(1000.0, 1.0), 5.0);  // same time: the last output
    EXPECT_DOUBLE_EQ(f.filter(-1000.0, 0.5), 5.0); // earlier: the last output
    EXPECT_DOUBLE_EQ(f.filter(10.0, 2.0), 7.5);    // as if those never came
}

TEST(OneEuro, ResetStartsAfresh) {
    OneEuroFilter f({kHalf, 0.0, kHalf});
    f.filter(0.0, 0.0);
    f.filter(10.0, 1.0);
    f.reset();
    EXPECT_FALSE(f.initialised());
    EXPECT_DOUBLE_EQ(f.filter(-3.0, 1.5), -3.0);
}

TEST(OneEuro, AConstantSignalStaysPut) {
    OneEuroFilter f({1.0, 0.01, 1.0});
    for (int i = 0; i < 50; ++i) EXPECT_DOUBLE_EQ(f.filter(123.25, i * 0.04), 123.25);
}

TEST(OneEuro, ABankFiltersEachChannelOnItsOwn) {
    OneEuroBank<3> bank({kHalf, 0.0, kHalf});
    auto y = bank.filter({0.0, 2.0, -4.0}, 0.0);
    EXPECT_EQ(y, (std::array<double, 3>{0.0, 2.0, -4.0}));
    y = bank.filter({10.0, 2.0, 4.0}, 1.0);
    EXPECT_EQ(y, (std::array<double, 3>{5.0, 2.0, 0.0}));
    bank.reset();
    y = bank.filter({1.0, 1.0, 1.0}, 2.0);
    EXPECT_EQ(y, (std::array<double, 3>{1.0, 1.0, 1.0}));
}
