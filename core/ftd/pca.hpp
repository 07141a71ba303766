#pragma once
// PCA over expression ratio images: the eigenERI space. With far fewer frames than pixels (the
// usual case: hundreds of frames, tens of thousands of values) the eigenvectors come from the
// N x N Gram matrix, which costs N^2 D instead of D^2 N.
//
// Thread-safety: a fitted Pca is immutable; project/reconstruct may run concurrently.

#include <vector>

#include <Eigen/Dense>

#include "core/common/result.hpp"

namespace ftd::texture {

struct PcaOptions {
    double varianceTarget = 0.97;  // keep the fewest components reaching this share
    int fixedComponents = 0;       // > 0: keep exactly this many (variance target ignored)
    int maxComponents = 0;         // > 0: never keep more than this many
};

struct Pca {
    Eigen::VectorXf mean;                // D
    Eigen::MatrixXf basis;               // D x K, orthonormal columns
    Eigen::VectorXd eigenvalues;         // K, descending (variance per component)
    double totalVariance = 0;            // sum of all eigenvalues
    std::vector<double> cumulativeShare;  // share of variance of the first 1..N components

    int components() const { return static_cast<int>(basis.cols()); }
    double keptShare() const;
    // The fewest components that reach `share` of the variance (of all N, not only those kept).
    int componentsFor(double share) const;

    Eigen::VectorXf project(const float *x) const;                  // K coefficients
    void reconstruct(const float *coefficients, float *out) const;  // D values
};

// Rows of `x` are samples (N x D). Requires N >= 2; Degenerate when all rows are equal.
Result<Pca> fitPca(const Eigen::MatrixXf &x, const PcaOptions &options);

}  // namespace ftd::texture
