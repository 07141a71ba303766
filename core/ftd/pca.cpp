#include "core/ftd/pca.hpp"

#include <algorithm>
#include <cmath>

namespace ftd::texture {

double Pca::keptShare() const {
    const int k = components();
    return k > 0 && k <= static_cast<int>(cumulativeShare.size()) ? cumulativeShare[k - 1] : 0.0;
}

int Pca::componentsFor(double share) const {
    for (std::size_t i = 0; i < cumulativeShare.size(); ++i) {
        if (cumulativeShare[i] >= share) return static_cast<int>(i) + 1;
    }
    return static_cast<int>(cumulativeShare.size());
}

Eigen::VectorXf Pca::project(const float *x) const {
    const Eigen::Map<const Eigen::VectorXf> v(x, mean.size());
    return basis.transpose() * (v - mean);
}

void Pca::reconstruct(const float *c, float *out) const {
    Eigen::Map<Eigen::VectorXf> o(out, mean.size());
    const Eigen::Map<const Eigen::VectorXf> cv(c, basis.cols());
    o.noalias() = mean + basis * cv;
}

Result<Pca> fitPca(const Eigen::MatrixXf &x, const PcaOptions &options) {
    const Eigen::Index n = x.rows(), d = x.cols();
    if (n < 2 || d < 1) return makeError(ErrorCode::InvalidArgument, "PCA needs at least 2 samples");
    Pca p;
    p.mean = x.colwise().mean().transpose();
    const Eigen::MatrixXf xc = x.rowwise() - p.mean.transpose();
    Eigen::VectorXd values;
    Eigen::MatrixXd vectors;  // columns: eigenvectors, in the smaller space
    const bool gram = n < d;
    if (gram) {
        const Eigen::MatrixXd g = (xc * xc.transpose()).cast<double>() / double(n - 1);
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(g);
        values = es.eigenvalues().reverse();
        vectors = es.eigenvectors().rowwise().reverse();
    } else {
        const Eigen::MatrixXd c = (xc.transpose() * xc).cast<double>() / double(n - 1);
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(c);
        values = es.eigenvalues().reverse();
        vectors = es.eigenvectors().rowwise().reverse();
    }
    values = values.cwiseMax(0.0);
    p.totalVariance = values.sum();
    if (!(p.totalVariance > 0)) {
        return makeError(ErrorCode::Degenerate, "PCA: all samples are identical (no variance)");
    }
    double acc = 0;
    for (Eigen::Index i = 0; i < values.size(); ++i) {
        acc += values[i];
        p.cumulativeShare.push_back(acc / p.totalVariance);
    }
    const int rank = static_cast<int>(std::count_if(values.data(), values.data() + values.size(),
                                                    [&](double v) { return v > 1e-12 * p.totalVariance; }));
    int k = 0;
    if (options.fixedComponents > 0) {
        k = options.fixedComponents;
    } else {
        while (k < rank && p.cumulativeShare[static_cast<std::size_t>(k)] < options.varianceTarget) ++k;
        ++k;
    }
    if (options.maxComponents > 0) k = std::min(k, options.maxComponents);
    k = std::max(1, std::min(k, rank));
    p.eigenvalues = values.head(k);
    if (gram) {
        // u_i = Xc^T v_i / sqrt((n-1) lambda_i)
        p.basis = (xc.transpose() * vectors.leftCols(k).cast<float>());
        for (int i = 0; i < k; ++i) {
            p.basis.col(i) /= static_cast<float>(std::sqrt(double(n - 1) * values[i]));
        }
    } else {
        p.basis = vectors.leftCols(k).cast<float>();
    }
    return p;
}

}  // namespace ftd::texture
