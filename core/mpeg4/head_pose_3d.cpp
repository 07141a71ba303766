#include "core/mpeg4/head_pose_3d.hpp"

#include <cmath>
#include <string>

#include <Eigen/Dense>

#include "core/mpeg4/fapu.hpp"

namespace ftd::mpeg4 {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d vec(const Point3 &p) { return {p.x, p.y, p.z}; }

Matrix3d skew(const Vector3d &v) {
    Matrix3d k;
    k << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    return k;
}

// exp([w]x): the rotation by |w| radians about w.
Matrix3d rotationOf(const Vector3d &w) {
    const double theta = w.norm();
    if (theta < 1e-12) return Matrix3d::Identity() + skew(w);
    const Matrix3d k = skew(w / theta);
    return Matrix3d::Identity() + std::sin(theta) * k + (1.0 - std::cos(theta)) * k * k;
}

// The rotation nearest `m` (det +1). A square matrix needs no QR preconditioner; without one
// Eigen instantiates a fraction of JacobiSVD (this file's decompositions were the longest compile
// of every build: 70 s at -O2, 111 s under ASan).
Matrix3d nearestRotation(const Matrix3d &m) {
    Eigen::JacobiSVD<Matrix3d, Eigen::NoQRPreconditioner> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Matrix3d d = Matrix3d::Identity();
    d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
    return svd.matrixU() * d * svd.matrixV().transpose();
}

bool finite(const Eigen::MatrixXd &m) { return m.allFinite(); }

// iBUG-68 mirror pairs: the landmark on the other side of the face (itself on the midline).
constexpr std::array<int, kIbugCount> kMirror = {
    16, 15, 14, 13, 12, 11, 10, 9,  8,  7,  6,  5,  4,  3,  2,  1,  0,   // jaw
    26, 25, 24, 23, 22, 21, 20, 19, 18, 17,                              // brows
    27, 28, 29, 30, 35, 34, 33, 32, 31,                                  // nose
    45, 44, 43, 42, 47, 46, 39, 38, 37, 36, 41, 40,                      // eyes
    54, 53, 52, 51, 50, 49, 48, 59, 58, 57, 56, 55,                      // outer lips
    64, 63, 62, 61, 60, 67, 66, 65};                                     // inner lips

}  // namespace

std::array<Point3, kFpCount> featurePoints3d(const MeanFace3d &face) {
    IbugLandmarks xy{}, z0{};
    for (std::size_t i = 0; i < kIbugCount; ++i) {
        xy[i] = {face[i].x, face[i].y};
        z0[i] = {face[i].z, 0.0};
    }
    const FeaturePoints a = fromIbug68(xy), b = fromIbug68(z0);
    std::array<Point3, kFpCount> out{};
    for (std::size_t k = 0; k < kFpCount; ++k) out[k] = {a[k].x, a[k].y, b[k].x};
    return out;
}

Point HeadPose3d::project(const Point3 &x) const {
    const double px = rotation[0][0] * x.x + rotation[0][1] * x.y + rotation[0][2] * x.z;
    const double py = rotation[1][0] * x.x + rotation[1][1] * x.y + rotation[1][2] * x.z;
    return {scale * px + translation.x, scale * py + translation.y};
}

// Ry(yaw) with positive yaw moves the nose tip (negative z) to the image's left, which is the
// face turning to its own right: head_yaw (positive left) is -yaw. Rx(pitch) with positive
// pitch moves the nose tip down: head_pitch (positive down) is +pitch. Rz(roll) with positive
// roll turns the face clockwise on screen, the top of the head to the image's right: the face
// tilting to its own left, head_roll (positive right) is -roll.
double HeadPose3d::pitchFap() const { return pitch / Fapus::kAu; }
double HeadPose3d::yawFap() const { return -yaw / Fapus::kAu; }
double HeadPose3d::rollFap() const { return -roll / Fapus::kAu; }

Result<HeadPose3d> fitHeadPose3d(const IbugLandmarks &landmarks, const MeanFace3d &face) {
    constexpr std::size_t n = kRigidLandmarks.size();
    Eigen::Matrix<double, 2, n> x;
    Eigen::Matrix<double, 3, n> X;
    for (std::size_t i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(kRigidLandmarks[i]);
        x.col(static_cast<Eigen::Index>(i)) << landmarks[k].x, landmarks[k].y;
        X.col(static_cast<Eigen::Index>(i)) = vec(face[k]);
    }
    if (!finite(x)) {
        return makeError(ErrorCode::Degenerate, "head pose 3D: landmarks are not finite");
    }
    const Eigen::Vector2d xm = x.rowwise().mean();
    const Vector3d Xm = X.rowwise().mean();
    const Eigen::Matrix<double, 2, n> dx = x.colwise() - xm;
    const Eigen::Matrix<double, 3, n> dX = X.colwise() - Xm;
    // The affine camera, made a scaled rotation: A = S M with S = (A A^T)^(1/2) and M's two rows
    // orthonormal (A's polar factor, U V^T of its SVD); the scale is the mean of A's singular
    // values, the square roots of the eigenvalues of the 2x2 A A^T.
    const Eigen::Matrix<double, 2, 3> A = (dx * dX.transpose()) * (dX * dX.transpose()).inverse();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig;
    eig.computeDirect(A * A.transpose());
    const Eigen::Vector2d sigma = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
    double s = 0.5 * (sigma(0) + sigma(1));
    if (!(sigma.minCoeff() > 1e-9 * s) || !(s > 1e-9) || !std::isfinite(s)) {
        return makeError(ErrorCode::Degenerate, "head pose 3D: the rigid landmarks coincide");
    }
    const Eigen::Matrix<double, 2, 3> M = eig.eigenvectors() * sigma.cwiseInverse().asDiagonal() *
                                          eig.eigenvectors().transpose() * A;
    Matrix3d R;
    R.row(0) = M.row(0);
    R.row(1) = M.row(1);
    R.row(2) = M.row(0).cross(M.row(1));
    R = nearestRotation(R);
    Eigen::Vector2d t = xm - s * (R * Xm).head<2>();

    // Gauss-Newton on rotation (left increment), scale and translation.
    Eigen::Matrix<double, 2, n> r;
    for (int iter = 0; iter < 6; ++iter) {
        Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Zero();
        Eigen::Matrix<double, 6, 1> Jtr = Eigen::Matrix<double, 6, 1>::Zero();
        for (std::size_t i = 0; i < n; ++i) {
            const auto c = static_cast<Eigen::Index>(i);
            const Vector3d rx = R * X.col(c);
            const Eigen::Vector2d p = s * rx.head<2>() + t;
            r.col(c) = x.col(c) - p;
            Eigen::Matrix<double, 2, 6> J;
            J.leftCols<3>() = -s * skew(rx).topRows<2>();
            J.col(3) = rx.head<2>();
            J.rightCols<2>() = Eigen::Matrix2d::Identity();
            JtJ += J.transpose() * J;
            Jtr += J.transpose() * r.col(c);
        }
        const Eigen::Matrix<double, 6, 1> d = JtJ.ldlt().solve(Jtr);
        if (!d.allFinite()) break;
        R = nearestRotation(rotationOf(d.head<3>()) * R);
        s += d(3);
        t += d.tail<2>();
        if (d.head<3>().norm() < 1e-7) break;
    }
    if (!(s > 1e-9)) return makeError(ErrorCode::Degenerate, "head pose 3D: no scale");
    HeadPose3d pose;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) pose.rotation[i][j] = R(i, j);
    pose.scale = s;
    pose.translation = {t.x(), t.y()};
    pose.yaw = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
    pose.pitch = std::atan2(R(2, 1), R(2, 2));
    pose.roll = std::atan2(R(1, 0), R(0, 0));
    double ss = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const auto c = static_cast<Eigen::Index>(i);
        const Eigen::Vector2d p = s * (R * X.col(c)).head<2>() + t;
        ss += (x.col(c) - p).squaredNorm();
    }
    pose.residual = std::sqrt(ss / n) / s;
    return pose;
}

namespace {

// What a pinhole camera adds to the frontal offset of the face point `x` turned by `pose`,
// beyond the scaled orthographic camera the pose is fitted with: the point came nearer the
// camera than in the frontal view by dz = x.z - (Ry(yaw) x).z, so it is magnified by about
// dz * s / f more than the face's origin is (the face is f / s of its own units away, its origin
// taken to be on the camera's axis), which shifts it by x.xy times that (to first order; see
// frontalFeaturePoints).
Point perspectiveShift(const HeadPose3d &pose, const Point3 &x, double focalPx) {
    if (!(focalPx > 0.0)) return {};
    // The turn's share only: see frontalFeaturePoints on why not the nod's.
    const double nearer = x.z - (std::cos(pose.yaw) * x.z - std::sin(pose.yaw) * x.x);
    return Point{x.x, x.y} * (nearer * pose.scale / focalPx);
}

// The inverse of a pose's in-plane part: an image offset back to an offset in the face's own x-y
// plane (see frontalFeaturePoints).
struct FrontalMap {
    double a, b, c, d, det;
    Point apply(const Point &off) const {
        return {(d * off.x - b * off.y) / det, (-c * off.x + a * off.y) / det};
    }
};

Result<FrontalMap> frontalMap(const HeadPose3d &pose) {
    const auto &R = pose.rotation;
    // The image offset of an in-plane face offset (dx, dy): s * [R00 R01; R10 R11].
    FrontalMap m{pose.scale * R[0][0], pose.scale * R[0][1], pose.scale * R[1][0],
                 pose.scale * R[1][1], 0.0};
    m.det = m.a * m.d - m.b * m.c;
    // det / scale^2 is R's cofactor of R22, which for a rotation is R22 = cos(yaw) cos(pitch):
    // below cos(70 deg) the back-projection would amplify landmark noise threefold and more.
    if (!(m.det > 0.342 * pose.scale * pose.scale)) {
        return makeError(ErrorCode::Degenerate, "head pose 3D: turned too far to see from the front");
    }
    return m;
}

}  // namespace

double focalLengthPx(double imageWidthPx, double horizontalFovDegrees) {
    if (!(imageWidthPx > 0.0) || !(horizontalFovDegrees > 0.0) ||
        !(horizontalFovDegrees <= kMaxHorizontalFovDegrees)) {
        return 0.0;
    }
    constexpr double kDeg = 3.14159265358979323846 / 180.0;
    return 0.5 * imageWidthPx / std::tan(0.5 * horizontalFovDegrees * kDeg);
}

Result<FeaturePoints> frontalFeaturePoints(const FeaturePoints &frame, const HeadPose3d &pose,
                                           const MeanFace3d &face, const TurnSlide *slide,
                                           double focalPx) {
    static const std::array<Point3, kFpCount> meanFps = featurePoints3d(kMeanFace3d);
    static const FeaturePoints meanSlide = fromIbug68(kTurnSlide);
    const std::array<Point3, kFpCount> fps3 = &face == &kMeanFace3d ? meanFps : featurePoints3d(face);
    auto map = frontalMap(pose);
    if (!map) return map.error();
    FeaturePoints slideFps;
    if (slide) slideFps = slide == &kTurnSlide ? meanSlide : fromIbug68(*slide);
    const double turn = slide ? std::tan(pose.yaw) : 0.0;
    FeaturePoints out;
    for (std::size_t k = 0; k < kFpCount; ++k) {
        const Point off = map->apply(frame[k] - pose.project(fps3[k]));
        out[k] = Point{fps3[k].x + off.x, fps3[k].y + off.y} - turn * slideFps[k] -
                 perspectiveShift(pose, fps3[k], focalPx);
    }
    return out;
}

Result<TurnSlide> learnTurnSlide(const std::vector<std::vector<IbugLandmarks>> &clips,
                                 const MeanFace3d &face, const std::vector<double> &focalPx) {
    if (!focalPx.empty() && focalPx.size() != clips.size()) {
        return makeError(ErrorCode::InvalidArgument,
                         "turn slide: " + std::to_string(focalPx.size()) + " focal lengths for " +
                             std::to_string(clips.size()) + " clips");
    }
    constexpr double kMinYawSd = 3.14159265358979323846 / 180.0;
    Eigen::Matrix<double, kIbugCount, 2> sum = Eigen::Matrix<double, kIbugCount, 2>::Zero();
    int used = 0;
    for (std::size_t c = 0; c < clips.size(); ++c) {
        const auto &views = clips[c];
        const double focal = focalPx.empty() ? 0.0 : focalPx[c];
        std::vector<Eigen::Vector3d> rows;
        std::vector<std::array<Point, kIbugCount>> frontal;
        for (const IbugLandmarks &v : views) {
            auto pose = fitHeadPose3d(v, face);
            if (!pose) continue;
            auto map = frontalMap(*pose);
            if (!map) continue;
            std::array<Point, kIbugCount> f{};
            for (std::size_t i = 0; i < kIbugCount; ++i) {
                const Point off = map->apply(v[i] - pose->project(face[i]));
                f[i] = Point{face[i].x + off.x, face[i].y + off.y} -
                       perspectiveShift(*pose, face[i], focal);
            }
            rows.emplace_back(1.0, std::tan(pose->yaw), std::tan(pose->pitch));
            frontal.push_back(f);
        }
        const auto n = static_cast<Eigen::Index>(rows.size());
        if (n < 20) continue;
        Eigen::MatrixXd X(n, 3), Y(n, 2 * static_cast<Eigen::Index>(kIbugCount));
        for (Eigen::Index r = 0; r < n; ++r) {
            X.row(r) = rows[static_cast<std::size_t>(r)].transpose();
            for (std::size_t i = 0; i < kIbugCount; ++i) {
                const Point &p = frontal[static_cast<std::size_t>(r)][i];
                Y(r, 2 * static_cast<Eigen::Index>(i)) = p.x;
                Y(r, 2 * static_cast<Eigen::Index>(i) + 1) = p.y;
            }
        }
        const Eigen::VectorXd tanYaw = X.col(1);
        const double yawSd = std::sqrt((tanYaw.array() - tanYaw.mean()).square().mean());
        if (!(yawSd >= std::tan(kMinYawSd))) continue;
        // Least squares by the normal equations: X's three columns (1, tan yaw, tan pitch) are
        // far from collinear once the yaw varies (checked above).
        const Eigen::MatrixXd beta = (X.transpose() * X).ldlt().solve(X.transpose() * Y);  // 3 x 136
        if (!beta.allFinite()) continue;
        for (std::size_t i = 0; i < kIbugCount; ++i) {
            sum(static_cast<Eigen::Index>(i), 0) += beta(1, 2 * static_cast<Eigen::Index>(i));
            sum(static_cast<Eigen::Index>(i), 1) += beta(1, 2 * static_cast<Eigen::Index>(i) + 1);
        }
        ++used;
    }
    if (used == 0) {
        return makeError(ErrorCode::Degenerate,
                         "turn slide: no clip has 20 views with the head turning (yaw sd >= 1 degree)");
    }
    sum /= static_cast<double>(used);
    TurnSlide out{};
    for (std::size_t i = 0; i < kIbugCount; ++i) {
        const auto a = static_cast<Eigen::Index>(i), m = static_cast<Eigen::Index>(kMirror[i]);
        // Mirrored, x and yaw both change sign (the x-slide stays) while y does not.
        out[i] = {0.5 * (sum(a, 0) + sum(m, 0)), 0.5 * (sum(a, 1) - sum(m, 1))};
    }
    return out;
}

Result<MeanFace3d> factoriseMeanFace(const std::vector<IbugLandmarks> &views) {
    const auto F = static_cast<Eigen::Index>(views.size());
    constexpr auto P = static_cast<Eigen::Index>(kIbugCount);
    if (F < 3) return makeError(ErrorCode::Degenerate, "mean face: fewer than 3 views");
    // Each view centred and scaled to unit outer-eye-corner distance, so every view weighs alike.
    Eigen::MatrixXd W(2 * F, P);
    for (Eigen::Index f = 0; f < F; ++f) {
        const IbugLandmarks &v = views[static_cast<std::size_t>(f)];
        Point c;
        for (const Point &p : v) c += p;
        c = c / static_cast<double>(kIbugCount);
        const double unit = distance(v[36], v[45]);
        if (!(unit > 0.0) || !std::isfinite(unit)) {
            return makeError(ErrorCode::Degenerate,
                             "mean face: view " + std::to_string(f) + " has coincident eye corners");
        }
        for (Eigen::Index i = 0; i < P; ++i) {
            W(2 * f, i) = (v[static_cast<std::size_t>(i)].x - c.x) / unit;
            W(2 * f + 1, i) = (v[static_cast<std::size_t>(i)].y - c.y) / unit;
        }
    }
    // The views' cameras from the rigid landmarks alone (an opening jaw or raised brows would
    // pass for a nod), then every landmark's 3D position by least squares over those cameras.
    constexpr auto R = static_cast<Eigen::Index>(kRigidLandmarks.size());
    Eigen::MatrixXd Wr(2 * F, R);
    for (Eigen::Index k = 0; k < R; ++k) Wr.col(k) = W.col(kRigidLandmarks[static_cast<std::size_t>(k)]);
    // Centred on the rigid landmarks: translation is the rigid centroid's.
    const Eigen::VectorXd rigidMean = Wr.rowwise().mean();
    Wr.colwise() -= rigidMean;
    W.colwise() -= rigidMean;
    // Rank 3 from the small square Gram matrix Wr^T Wr (R x R; a square SVD needs no QR
    // preconditioner): its singular values are Wr's squared, its V is Wr's, and with
    // Wr = U S V^T the cameras U S^(1/2) are Wr V S^(-1/2).
    Eigen::JacobiSVD<Eigen::MatrixXd, Eigen::NoQRPreconditioner> gram(Wr.transpose() * Wr, Eigen::ComputeFullV);
    const Eigen::Vector3d sv = gram.singularValues().head<3>().cwiseSqrt();
    if (!(sv(2) > 1e-6 * sv(0))) return makeError(ErrorCode::Degenerate, "mean face: the views are flat");
    const Eigen::MatrixXd M = Wr * gram.matrixV().leftCols<3>() * sv.cwiseSqrt().cwiseInverse().asDiagonal();

    // Metric upgrade: L = Q Q^T such that each view's two rows of M Q are orthogonal and of
    // equal length.
    auto g = [](const Eigen::RowVector3d &a, const Eigen::RowVector3d &b) {
        Eigen::Matrix<double, 1, 6> r;
        r << a(0) * b(0), a(0) * b(1) + a(1) * b(0), a(0) * b(2) + a(2) * b(0), a(1) * b(1),
            a(1) * b(2) + a(2) * b(1), a(2) * b(2);
        return r;
    };
    Eigen::MatrixXd G(2 * F + 1, 6);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(2 * F + 1);
    Eigen::Matrix<double, 1, 6> norm = Eigen::Matrix<double, 1, 6>::Zero();
    for (Eigen::Index f = 0; f < F; ++f) {
        const Eigen::RowVector3d m1 = M.row(2 * f), m2 = M.row(2 * f + 1);
        G.row(2 * f) = g(m1, m1) - g(m2, m2);
        G.row(2 * f + 1) = g(m1, m2);
        norm += g(m1, m1) + g(m2, m2);
    }
    // Mean squared row length 1 (the views are at unit scale), weighted like all the rest.
    G.row(2 * F) = norm / (2.0 * static_cast<double>(F)) * std::sqrt(static_cast<double>(F));
    rhs(2 * F) = std::sqrt(static_cast<double>(F));
    const Eigen::Matrix<double, 6, 1> l = (G.transpose() * G).ldlt().solve(G.transpose() * rhs);
    Matrix3d L;
    L << l(0), l(1), l(2), l(1), l(3), l(4), l(2), l(4), l(5);
    Eigen::SelfAdjointEigenSolver<Matrix3d> eig(L);
    if (!(eig.eigenvalues().minCoeff() > 0.0)) {
        return makeError(ErrorCode::Degenerate,
                         "mean face: the views do not rotate enough to give depth");
    }
    const Matrix3d Q = eig.eigenvectors() * eig.eigenvalues().cwiseSqrt().asDiagonal();
    const Eigen::MatrixXd Mq = M * Q;
    // Each landmark where the cameras Mq put it best: (Mq^T Mq) X = Mq^T w.
    Eigen::MatrixXd shape = (Mq.transpose() * Mq).ldlt().solve(Mq.transpose() * W);  // 3 x 68

    // The views' mean rotation becomes the frontal one.
    Matrix3d sum = Matrix3d::Zero();
    for (Eigen::Index f = 0; f < F; ++f) {
        Vector3d r1 = Mq.row(2 * f).transpose(), r2 = Mq.row(2 * f + 1).transpose();
        r1.normalize();
        r2 = (r2 - r2.dot(r1) * r1).normalized();
        Matrix3d Rf;
        Rf.row(0) = r1.transpose();
        Rf.row(1) = r2.transpose();
        Rf.row(2) = r1.cross(r2).transpose();
        sum += Rf;
    }
    shape = nearestRotation(sum) * shape;
    // Orthographic views cannot tell a face from its depth mirror: the nose points at the camera.
    const double eyeZ = 0.25 * (shape(2, 36) + shape(2, 39) + shape(2, 42) + shape(2, 45));
    if (shape(2, 30) > eyeZ) shape.row(2) *= -1.0;

    // Symmetric: turn the face half way onto its mirror image (removes a residual yaw or roll of
    // the mean view), then average each landmark with its mirrored partner.
    auto centred = [](Eigen::MatrixXd m) {
        const Vector3d c = m.rowwise().mean();
        return Eigen::MatrixXd(m.colwise() - c);
    };
    auto mirrored = [&](const Eigen::MatrixXd &m) {
        Eigen::MatrixXd out(3, P);
        for (Eigen::Index i = 0; i < P; ++i) {
            out.col(i) = m.col(kMirror[static_cast<std::size_t>(i)]);
            out(0, i) = -out(0, i);
        }
        return out;
    };
    shape = centred(shape);
    for (int pass = 0; pass < 2; ++pass) {
        const Eigen::MatrixXd mir = mirrored(shape);
        const Matrix3d H = shape * mir.transpose();
        const Matrix3d toMirror = nearestRotation(H.transpose());
        const Eigen::AngleAxisd aa(toMirror);
        shape = Eigen::AngleAxisd(0.5 * aa.angle(), aa.axis()).toRotationMatrix() * shape;
    }
    shape = 0.5 * (shape + mirrored(shape));

    // Units: outer eye corners 100 apart; origin at the rigid landmarks' centroid.
    const double unit = (shape.col(45) - shape.col(36)).norm();
    if (!(unit > 0.0) || !shape.allFinite()) {
        return makeError(ErrorCode::Degenerate, "mean face: a degenerate shape");
    }
    shape *= 100.0 / unit;
    Vector3d c = Vector3d::Zero();
    for (int k : kRigidLandmarks) c += shape.col(k);
    shape.colwise() -= c / static_cast<double>(kRigidLandmarks.size());
    MeanFace3d out{};
    for (Eigen::Index i = 0; i < P; ++i) {
        out[static_cast<std::size_t>(i)] = {shape(0, i), shape(1, i), shape(2, i)};
    }
    return out;
}

}  // namespace ftd::mpeg4
