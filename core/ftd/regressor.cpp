#include "core/ftd/regressor.hpp"

#include <svm.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <istream>
#include <map>
#include <memory>
#include <ostream>


namespace ftd::texture {

const char *toString(RegressorKind kind) {
    switch (kind) {
        case RegressorKind::EpsRbf: return "eps-rbf";
        case RegressorKind::NuRbf: return "nu-rbf";
        case RegressorKind::EpsLinear: return "eps-linear";
        case RegressorKind::NuLinear: return "nu-linear";
        case RegressorKind::Ridge: return "ridge";
    }
    return "?";
}

Result<RegressorKind> parseRegressorKind(const std::string &t) {
    for (auto k : {RegressorKind::EpsRbf, RegressorKind::NuRbf, RegressorKind::EpsLinear,
                   RegressorKind::NuLinear, RegressorKind::Ridge}) {
        if (t == toString(k)) return k;
    }
    return makeError(ErrorCode::InvalidArgument,
                     "regressor '" + t + "' is not one of nu-rbf, eps-rbf, nu-linear, eps-linear, ridge");
}

double ColumnScores::meanMse() const {
    double s = 0;
    for (double v : mse) s += v;
    return mse.empty() ? 0 : s / double(mse.size());
}
double ColumnScores::meanScc() const {
    double s = 0;
    for (double v : scc) s += v;
    return scc.empty() ? 0 : s / double(scc.size());
}

ColumnScores scoreColumns(const Eigen::MatrixXd &t, const Eigen::MatrixXd &p) {
    ColumnScores s;
    for (Eigen::Index k = 0; k < t.cols(); ++k) {
        const Eigen::VectorXd a = t.col(k), b = p.col(k);
        s.mse.push_back((a - b).squaredNorm() / double(a.size()));
        const Eigen::VectorXd ac = a.array() - a.mean(), bc = b.array() - b.mean();
        const double den = ac.squaredNorm() * bc.squaredNorm();
        s.scc.push_back(den > 0 ? std::pow(ac.dot(bc), 2) / den : 0.0);
    }
    return s;
}

namespace {

void quiet(const char *) {}

bool isRbf(RegressorKind k) { return k == RegressorKind::EpsRbf || k == RegressorKind::NuRbf; }

// libsvm's problem over a dense matrix (every feature present, index 1..F, -1 terminated).
struct SvmProblem {
    std::vector<svm_node> nodes;
    std::vector<svm_node *> rows;
    std::vector<double> y;
    svm_problem prob{};
    explicit SvmProblem(const Eigen::MatrixXd &x) {
        const int n = static_cast<int>(x.rows()), f = static_cast<int>(x.cols());
        nodes.resize(static_cast<std::size_t>(n) * (f + 1));
        rows.resize(static_cast<std::size_t>(n));
        y.resize(static_cast<std::size_t>(n));
        for (int i = 0; i < n; ++i) {
            svm_node *r = &nodes[static_cast<std::size_t>(i) * (f + 1)];
            rows[static_cast<std::size_t>(i)] = r;
            for (int j = 0; j < f; ++j) r[j] = svm_node{j + 1, x(i, j)};
            r[f] = svm_node{-1, 0.0};
        }
        prob.l = n;
        prob.x = rows.data();
        prob.y = y.data();
    }
};

struct ModelDeleter {
    void operator()(svm_model *m) const { svm_free_and_destroy_model(&m); }
};

svm_parameter svmParameter(RegressorKind kind, double c, double gamma, double nuOrEps) {
    svm_parameter p{};
    const bool nu = kind == RegressorKind::NuRbf || kind == RegressorKind::NuLinear;
    p.svm_type = nu ? NU_SVR : EPSILON_SVR;
    p.kernel_type = isRbf(kind) ? RBF : LINEAR;
    p.gamma = gamma;
    p.C = c;
    p.nu = nu ? nuOrEps : 0.5;
    p.p = nu ? 0.1 : nuOrEps;
    p.cache_size = 100;
    p.eps = 1e-3;
    p.shrinking = 1;
    p.probability = 0;
    return p;
}

struct Standardiser {
    Eigen::VectorXd mean, scale;
    static Standardiser fit(const Eigen::MatrixXd &m, bool common = false) {
        Standardiser s;
        s.mean = m.colwise().mean().transpose();
        s.scale = ((m.rowwise() - s.mean.transpose()).array().square().colwise().sum() /
                   std::max<double>(1.0, double(m.rows() - 1)))
                      .sqrt()
                      .transpose();
        if (common) s.scale.setConstant(std::sqrt(s.scale.array().square().mean()));
        for (Eigen::Index i = 0; i < s.scale.size(); ++i) {
            if (!(s.scale[i] > 1e-9)) s.scale[i] = 1.0;  // a constant column stays as is
        }
        return s;
    }
    Eigen::MatrixXd apply(const Eigen::MatrixXd &m) const {
        return (m.rowwise() - mean.transpose()).array().rowwise() / scale.transpose().array();
    }
};

}  // namespace

Result<FapRegressor> FapRegressor::trainWith(const Eigen::MatrixXd &x, const Eigen::MatrixXd &y,
                                             RegressorKind kind, double c, double gamma,
                                             double nuOrEps, double lambda, bool commonInputScale) {
    if (x.rows() != y.rows() || x.rows() < 2 || x.cols() < 1 || y.cols() < 1) {
        return makeError(ErrorCode::InvalidArgument, "regressor: need N >= 2 matching rows");
    }
    if (!x.allFinite() || !y.allFinite()) {
        return makeError(ErrorCode::InvalidArgument, "regressor: inputs or targets are not finite");
    }
    svm_set_print_string_function(&quiet);
    FapRegressor r;
    r.kind_ = kind;
    r.rbf_ = isRbf(kind);
    r.gamma_ = gamma;
    const Standardiser sx = Standardiser::fit(x, commonInputScale), sy = Standardiser::fit(y);
    r.inMean_ = sx.mean;
    r.inScale_ = sx.scale;
    r.outMean_ = sy.mean;
    r.outScale_ = sy.scale;
    const Eigen::MatrixXd xs = sx.apply(x), ys = sy.apply(y);
    const Eigen::Index n = x.rows(), f = x.cols(), k = y.cols();

    if (kind == RegressorKind::Ridge) {
        // [X 1] w = y with an unpenalised bias: centred inputs make the bias the mean (0).
        const Eigen::MatrixXd a = xs.transpose() * xs + lambda * Eigen::MatrixXd::Identity(f, f);
        r.coef_ = a.ldlt().solve(xs.transpose() * ys);
        r.rho_ = Eigen::VectorXd::Zero(k);
        return r;
    }

    SvmProblem prob(xs);
    const svm_parameter param = svmParameter(kind, c, gamma, nuOrEps);
    std::vector<std::unique_ptr<svm_model, ModelDeleter>> models;
    std::map<int, int> svRow;  // training index -> row in sv_
    for (Eigen::Index j = 0; j < k; ++j) {
        for (Eigen::Index i = 0; i < n; ++i) prob.y[static_cast<std::size_t>(i)] = ys(i, j);
        if (const char *err = svm_check_parameter(&prob.prob, &param)) {
            return makeError(ErrorCode::InvalidArgument, std::string("libsvm: ") + err);
        }
        models.emplace_back(svm_train(&prob.prob, &param));
        const svm_model *m = models.back().get();
        for (int s = 0; s < m->l; ++s) svRow.emplace(m->sv_indices[s] - 1, 0);
    }
    r.rho_.resize(k);
    if (r.rbf_) {
        int row = 0;
        for (auto &kv : svRow) kv.second = row++;
        r.sv_.resize(row, f);
        for (const auto &[idx, rr] : svRow) r.sv_.row(rr) = xs.row(idx);
        r.coef_ = Eigen::MatrixXd::Zero(row, k);
        for (Eigen::Index j = 0; j < k; ++j) {
            const svm_model *m = models[static_cast<std::size_t>(j)].get();
            for (int s = 0; s < m->l; ++s) r.coef_(svRow[m->sv_indices[s] - 1], j) = m->sv_coef[0][s];
            r.rho_[j] = m->rho[0];
        }
    } else {
        r.coef_ = Eigen::MatrixXd::Zero(f, k);
        for (Eigen::Index j = 0; j < k; ++j) {
            const svm_model *m = models[static_cast<std::size_t>(j)].get();
            for (int s = 0; s < m->l; ++s) r.coef_.col(j) += m->sv_coef[0][s] * xs.row(m->sv_indices[s] - 1).transpose();
            r.rho_[j] = m->rho[0];
        }
    }
    return r;
}

void FapRegressor::predict(const double *in, float *out) const {
    const Eigen::Index f = inMean_.size(), k = outScale_.size();
    Eigen::VectorXd x(f);
    for (Eigen::Index i = 0; i < f; ++i) x[i] = (in[i] - inMean_[i]) / inScale_[i];
    Eigen::VectorXd y;
    if (rbf_) {
        const Eigen::VectorXd d2 = (sv_.rowwise() - x.transpose()).rowwise().squaredNorm();
        const Eigen::VectorXd kv = (-gamma_ * d2.array()).exp();
        y = coef_.transpose() * kv - rho_;
    } else {
        y = coef_.transpose() * x - rho_;
    }
    for (Eigen::Index j = 0; j < k; ++j) out[j] = static_cast<float>(outMean_[j] + outScale_[j] * y[j]);
}

Eigen::MatrixXd FapRegressor::predict(const Eigen::MatrixXd &x) const {
    Eigen::MatrixXd out(x.rows(), outputs());
    std::vector<float> buf(static_cast<std::size_t>(outputs()));
    for (Eigen::Index i = 0; i < x.rows(); ++i) {
        const Eigen::VectorXd row = x.row(i).transpose();
        predict(row.data(), buf.data());
        for (int j = 0; j < outputs(); ++j) out(i, j) = buf[static_cast<std::size_t>(j)];
    }
    return out;
}

Result<FapRegressor> FapRegressor::train(const Eigen::MatrixXd &x, const Eigen::MatrixXd &y,
                                         const RegressorOptions &o, RegressorSearch *search) {
    const int folds = std::max(2, o.folds);
    if (x.rows() < 2 * folds) {
        return makeError(ErrorCode::InvalidArgument,
                         "regressor: " + std::to_string(x.rows()) + " samples are too few for " +
                             std::to_string(folds) + "-fold cross-validation");
    }
    // The search set: leading components, evenly spaced samples.
    const Eigen::Index kc = std::min<Eigen::Index>(std::max(1, o.searchComponents), y.cols());
    const Eigen::Index ns = std::min<Eigen::Index>(x.rows(), std::max(2 * folds, o.searchMaxSamples));
    Eigen::MatrixXd xs(ns, x.cols()), ysub(ns, kc);
    for (Eigen::Index i = 0; i < ns; ++i) {
        const Eigen::Index src = i * x.rows() / ns;
        xs.row(i) = x.row(src);
        ysub.row(i) = y.row(src).head(kc);
    }
    const double d = double(x.cols());
    struct Point {
        double c, gamma, ne, lambda;
    };
    std::vector<Point> grid;
    switch (o.kind) {
        case RegressorKind::EpsRbf:
        case RegressorKind::NuRbf:
            for (double c : {0.5, 2.0, 8.0})
                for (double g : {0.25, 1.0, 4.0})
                    for (double ne : o.kind == RegressorKind::NuRbf ? std::vector<double>{0.3, 0.6}
                                                                     : std::vector<double>{0.1, 0.3})
                        grid.push_back({c, g / d, ne, 0});
            break;
        case RegressorKind::EpsLinear:
        case RegressorKind::NuLinear:
            for (double c : {0.05, 0.5})
                for (double ne : o.kind == RegressorKind::NuLinear ? std::vector<double>{0.3, 0.6}
                                                                    : std::vector<double>{0.1, 0.3})
                    grid.push_back({c, 0, ne, 0});
            break;
        case RegressorKind::Ridge:
            for (double l : {0.1, 1.0, 10.0, 100.0, 1000.0}) grid.push_back({0, 0, 0, l});
            break;
    }
    const auto start = std::chrono::steady_clock::now();
    RegressorSearch best;
    best.cvMse = 1e300;
    int tried = 0;
    bool truncated = false;
    for (const Point &g : grid) {
        const double spent =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (tried > 0 && spent > o.searchSeconds) {
            truncated = true;
            break;
        }
        Eigen::MatrixXd pred(ns, kc), truth(ns, kc);
        for (int f = 0; f < folds; ++f) {
            const Eigen::Index b = f * ns / folds, e = (f + 1) * ns / folds;
            Eigen::MatrixXd xt(ns - (e - b), x.cols()), yt(ns - (e - b), kc);
            xt << xs.topRows(b), xs.bottomRows(ns - e);
            yt << ysub.topRows(b), ysub.bottomRows(ns - e);
            auto m = trainWith(xt, yt, o.kind, g.c, g.gamma, g.ne, g.lambda, o.commonInputScale);
            if (!m) return m.error();
            pred.middleRows(b, e - b) = m->predict(xs.middleRows(b, e - b));
        }
        // Scores in units of each component's spread, so components weigh alike.
        Eigen::MatrixXd tn = ysub, pn = pred;
        for (Eigen::Index j = 0; j < kc; ++j) {
            const double m = ysub.col(j).mean();
            const double sd = std::sqrt((ysub.col(j).array() - m).square().mean());
            if (sd > 0) {
                tn.col(j) = (ysub.col(j).array() - m) / sd;
                pn.col(j) = (pred.col(j).array() - m) / sd;
            }
        }
        const ColumnScores s = scoreColumns(tn, pn);
        ++tried;
        if (s.meanMse() < best.cvMse) {
            best = RegressorSearch{g.c, g.gamma, g.ne, g.lambda, s.meanMse(), s.meanScc(), 0, false};
        }
    }
    best.tried = tried;
    best.truncated = truncated;
    if (search) *search = best;
    return trainWith(x, y, o.kind, best.c, best.gamma, best.nuOrEpsilon, best.lambda, o.commonInputScale);
}

void FapRegressor::write(BinaryWriter &w) const {
    w.u32(static_cast<std::uint32_t>(kind_));
    w.u32(rbf_ ? 1 : 0);
    w.f64(gamma_);
    w.vec(inMean_);
    w.vec(inScale_);
    w.vec(outMean_);
    w.vec(outScale_);
    w.mat(sv_);
    w.mat(coef_);
    w.vec(rho_);
}

Result<FapRegressor> FapRegressor::read(BinaryReader &r) {
    FapRegressor m;
    const std::uint32_t kind = r.u32();
    if (kind > static_cast<std::uint32_t>(RegressorKind::Ridge)) r.fail("unknown regressor kind");
    m.kind_ = static_cast<RegressorKind>(kind);
    m.rbf_ = r.u32() != 0;
    m.gamma_ = r.f64();
    m.inMean_ = r.vec();
    m.inScale_ = r.vec();
    m.outMean_ = r.vec();
    m.outScale_ = r.vec();
    m.sv_ = r.mat();
    m.coef_ = r.mat();
    m.rho_ = r.vec();
    if (!r.ok()) return makeError(ErrorCode::ParseError, "regressor: " + r.error());
    const Eigen::Index f = m.inMean_.size(), k = m.outScale_.size();
    const bool shapes = m.inScale_.size() == f && m.outMean_.size() == k && m.rho_.size() == k &&
                        f > 0 && k > 0 &&
                        (m.rbf_ ? (m.sv_.cols() == f && m.coef_.rows() == m.sv_.rows() && m.coef_.cols() == k)
                                : (m.coef_.rows() == f && m.coef_.cols() == k));
    if (!shapes) return makeError(ErrorCode::ParseError, "regressor: inconsistent sizes");
    return m;
}

}  // namespace ftd::texture
