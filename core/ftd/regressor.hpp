#pragma once
// The SVR bank: one regressor per eigenERI coefficient, from the 31 FAPs (the paper's step 5).
//
// Training uses libsvm (epsilon-SVR or nu-SVR, linear or RBF kernel) or closed-form ridge as a
// baseline. Hyper-parameters come from a small grid scored by k-fold cross-validation on
// contiguous blocks (neighbouring video frames are near copies, so interleaved folds flatter any
// regressor), on the leading components, bounded in time; the winner is used for every
// component. One kernel width for all components lets prediction share the kernel evaluations:
// the bank keeps the union of all support vectors and a coefficient matrix, so a prediction is
// one pass over the support vectors and one small matrix-vector product. For linear kernels
// the bank collapses to a weight matrix.
//
// Inputs are standardised per FAP and outputs per component (both stored in the bank).
// Thread-safety: a trained FapRegressor is immutable; predict() may run concurrently.

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "core/common/result.hpp"
#include "core/ftd/binary_io.hpp"

namespace ftd::texture {

enum class RegressorKind { EpsRbf, NuRbf, EpsLinear, NuLinear, Ridge };

const char *toString(RegressorKind kind);                       // "nu-rbf", ...
Result<RegressorKind> parseRegressorKind(const std::string &text);  // names the bad value

struct RegressorOptions {
    RegressorKind kind = RegressorKind::NuRbf;
    int folds = 3;                  // contiguous-block folds for the grid search
    int searchComponents = 3;       // the grid is scored on this many leading components
    int searchMaxSamples = 600;     // and on at most this many evenly spaced samples
    double searchSeconds = 30.0;    // the grid stops when this is spent (the best so far wins)
    // Inputs are centred per FAP and divided by one common spread (true), or each by its own
    // (false). FAPU already make FAPs comparable; per-FAP scaling would blow a FAP that barely
    // moves (tracking jitter only) up to the weight of the jaw.
    bool commonInputScale = true;
};

struct RegressorSearch {  // what the grid search found
    double c = 0, gamma = 0, nuOrEpsilon = 0, lambda = 0;
    double cvMse = 0;      // mean over searched components, in standardised output units
    double cvScc = 0;      // mean squared correlation over searched components
    int tried = 0;         // grid points scored
    bool truncated = false;  // the time budget ran out before the grid did
};

class FapRegressor {
public:
    FapRegressor() = default;

    // x: N x F inputs (FAPs), y: N x K targets (coefficients). Requires N >= 2 * folds.
    static Result<FapRegressor> train(const Eigen::MatrixXd &x, const Eigen::MatrixXd &y,
                                      const RegressorOptions &options,
                                      RegressorSearch *search = nullptr);

    // Trains with fixed hyper-parameters (no search): used by the search itself and by tests.
    static Result<FapRegressor> trainWith(const Eigen::MatrixXd &x, const Eigen::MatrixXd &y,
                                          RegressorKind kind, double c, double gamma,
                                          double nuOrEpsilon, double lambda,
                                          bool commonInputScale = true);

    int inputs() const { return static_cast<int>(inMean_.size()); }
    int outputs() const { return static_cast<int>(outScale_.size()); }
    RegressorKind kind() const { return kind_; }
    int supportVectors() const { return static_cast<int>(sv_.rows()); }

    // Requires in[inputs()], out[outputs()].
    void predict(const double *in, float *out) const;
    Eigen::MatrixXd predict(const Eigen::MatrixXd &x) const;  // N x K

    void write(BinaryWriter &out) const;
    // Fails (ParseError) on inconsistent sizes; the reader's error is checked by the caller.
    static Result<FapRegressor> read(BinaryReader &in);

private:
    RegressorKind kind_ = RegressorKind::NuRbf;
    bool rbf_ = true;
    double gamma_ = 0;
    Eigen::VectorXd inMean_, inScale_;    // x' = (x - mean) / scale
    Eigen::VectorXd outMean_, outScale_;  // y = mean + scale * y'
    Eigen::MatrixXd sv_;     // M x F standardised support vectors (RBF)
    Eigen::MatrixXd coef_;   // M x K (RBF) or F x K weights (linear)
    Eigen::VectorXd rho_;    // K
};

// Scores of a prediction against the truth, per column: mean squared error and the squared
// correlation coefficient (the paper's Fig. 5 measures).
struct ColumnScores {
    std::vector<double> mse, scc;
    double meanMse() const;
    double meanScc() const;
};
ColumnScores scoreColumns(const Eigen::MatrixXd &truth, const Eigen::MatrixXd &prediction);

}  // namespace ftd::texture
