#pragma once
// The One Euro filter (Casiez, Roussel and Vogel, CHI 2012): a first-order low-pass filter whose
// cut-off frequency rises with the signal's speed, so a still signal is smoothed hard (jitter
// goes) while a fast one is followed closely (little lag). The live tracker runs one per FAP.
//
//   alpha(fc, dt) = 1 / (1 + tau / dt),  tau = 1 / (2 pi fc)
//   dx_hat = dx_hat' + alpha(dCutoff, dt) (dx - dx_hat'),   dx = (x - x_hat') / dt
//   fc     = minCutoff + beta |dx_hat|
//   x_hat  = x_hat' + alpha(fc, dt) (x - x_hat')
//
// Plain values: no shared state; not thread-safe per object (one owner updates it).

#include <array>
#include <cstddef>

namespace ftd::track {

struct OneEuroParams {
    double minCutoff = 1.0;  // Hz: the cut-off of a still signal (lower = smoother, more lag)
    double beta = 0.0;       // s per signal unit: how fast the cut-off rises with speed
    double dCutoff = 1.0;    // Hz: the cut-off of the speed estimate
};

class OneEuroFilter {
public:
    explicit OneEuroFilter(OneEuroParams params = {}) : params_(params) {}

    // The filtered value of sample `x` taken at time `t` (seconds). The first sample after
    // construction or reset() passes through unchanged. A sample whose time is not after the
    // previous one (a repeated or out-of-order timestamp) cannot be filtered: the previous
    // output is returned and the filter's state is left as it was.
    double filter(double x, double t);

    void reset() { initialised_ = false; }
    bool initialised() const { return initialised_; }
    const OneEuroParams &params() const { return params_; }

    // The smoothing factor of a first-order low-pass with cut-off fc (Hz) for a step of dt (s).
    static double alpha(double cutoff, double dt);

private:
    OneEuroParams params_;
    bool initialised_ = false;
    double x_ = 0.0;   // last output
    double dx_ = 0.0;  // last filtered speed
    double t_ = 0.0;
};

// N independent One Euro filters sharing one set of parameters and one clock.
template <std::size_t N>
class OneEuroBank {
public:
    explicit OneEuroBank(OneEuroParams params = {}) { filters_.fill(OneEuroFilter(params)); }

    std::array<double, N> filter(const std::array<double, N> &x, double t) {
        std::array<double, N> out{};
        for (std::size_t i = 0; i < N; ++i) out[i] = filters_[i].filter(x[i], t);
        return out;
    }
    void reset() {
        for (auto &f : filters_) f.reset();
    }

private:
    std::array<OneEuroFilter, N> filters_;
};

}  // namespace ftd::track
