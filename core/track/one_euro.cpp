#include "core/track/one_euro.hpp"

#include <cmath>

namespace ftd::track {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

double OneEuroFilter::alpha(double cutoff, double dt) {
    const double tau = 1.0 / (2.0 * kPi * cutoff);
    return 1.0 / (1.0 + tau / dt);
}

double OneEuroFilter::filter(double x, double t) {
    if (!initialised_) {
        initialised_ = true;
        x_ = x;
        dx_ = 0.0;
        t_ = t;
        return x_;
    }
    const double dt = t - t_;
    if (!(dt > 0.0)) return x_;
    const double dx = (x - x_) / dt;
    dx_ += alpha(params_.dCutoff, dt) * (dx - dx_);
    const double cutoff = params_.minCutoff + params_.beta * std::abs(dx_);
    x_ += alpha(cutoff, dt) * (x - x_);
    t_ = t;
    return x_;
}

}  // namespace ftd::track
