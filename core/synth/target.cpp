#include "core/synth/target.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "core/ftd/face_geometry.hpp"
#include "core/mpeg4/ibug68.hpp"

namespace ftd::synth {

namespace {

// How far expressions may carry the face hull, in eye distances: brows rise, the jaw drops
// (open_jaw of 1000 MNS is about a third of an eye distance; a yawn reaches three times that),
// plus the composite feather. Points moved beyond are held inside (see TargetWarp).
constexpr double kMarginSide = 0.30;
constexpr double kMarginTop = 0.35;
constexpr double kMarginBottom = 1.00;

cv::Rect regionOf(const std::vector<Point> &control, double es, cv::Size image) {
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    const std::size_t hull = mpeg4::kFpCount + texture::kForeheadCount + texture::kCheekCount;
    for (std::size_t i = 0; i < hull; ++i) {
        x0 = std::min(x0, control[i].x);
        x1 = std::max(x1, control[i].x);
        y0 = std::min(y0, control[i].y);
        y1 = std::max(y1, control[i].y);
    }
    const int l = static_cast<int>(std::floor(x0 - kMarginSide * es));
    const int r = static_cast<int>(std::ceil(x1 + kMarginSide * es));
    const int t = static_cast<int>(std::floor(y0 - kMarginTop * es));
    const int b = static_cast<int>(std::ceil(y1 + kMarginBottom * es));
    return cv::Rect(l, t, r - l + 1, b - t + 1) & cv::Rect(cv::Point(0, 0), image);
}

std::string describeBox(const cv::Rect2d &r) {
    std::ostringstream os;
    os << static_cast<int>(std::lround(r.width)) << "x" << static_cast<int>(std::lround(r.height))
       << " at (" << static_cast<int>(std::lround(r.x)) << "," << static_cast<int>(std::lround(r.y)) << ")";
    return os.str();
}

Result<cv::Mat> asBgr(const cv::Mat &image) {
    if (image.empty()) return makeError(ErrorCode::InvalidArgument, "the target image is empty");
    if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
        return makeError(ErrorCode::InvalidArgument,
                         "the target image must be 8-bit grey or BGR, got type " + std::to_string(image.type()));
    }
    cv::Mat bgr;
    if (image.channels() == 1) cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
    else bgr = image.clone();
    return bgr;
}

}  // namespace

Result<TargetFace> enrolTarget(const cv::Mat &image, const mpeg4::FeaturePoints &fps,
                               const EnrolOptions &options) {
    auto bgr = asBgr(image);
    if (!bgr) return bgr.error();
    if (!fps.allFinite()) return makeError(ErrorCode::InvalidArgument, "the target's FPs are not finite");
    TargetFace t;
    t.image = std::move(*bgr);
    t.fps = fps;
    const cv::Size size = t.image.size();
    // How far the FPs run off the image, in eye distances: a portrait cropped tight at the chin
    // or at one cheek is driven (the warp samples beyond its edge as the edge, and nothing beyond
    // the edge is ever shown), up to options.maxOutside.
    t.eyeDistance = distance(fps.at(3, 5), fps.at(3, 6));
    const double es = t.eyeDistance;
    double worst = 0;
    std::size_t worstFp = 0;
    for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) {
        const Point p = fps[i];
        const double off = std::max({-p.x, -p.y, p.x - (size.width - 1), p.y - (size.height - 1), 0.0});
        if (off > worst) worst = off, worstFp = i;
    }
    if (worst > 0 && !(es > 0 && worst <= options.maxOutside * es)) {
        const Point p = fps[worstFp];
        std::ostringstream os;
        os.precision(3);
        os << "the target face leaves the image: FP " << mpeg4::kProductFps[worstFp].toString() << " is at (" << p.x
           << ", " << p.y << ") in a " << size.width << "x" << size.height << " image, "
           << (es > 0 ? worst / es : 0.0) << " eye distances beyond its edge (at most " << options.maxOutside
           << " can be driven: use a picture with more room around the face)";
        return makeError(ErrorCode::InvalidArgument, os.str());
    }
    if (worst > 0) {
        std::ostringstream os;
        os.precision(2);
        os << "the face runs off the image by " << worst / es << " eye distances (FP "
           << mpeg4::kProductFps[worstFp].toString() << "): it is driven, and what lies beyond the edge is never shown";
        t.runsOff = os.str();
    }
    if (!(t.eyeDistance >= options.minEyeDistance)) {
        std::ostringstream os;
        os.precision(3);
        os << "the target face is too small: " << t.eyeDistance << " px between the pupils, at least "
           << options.minEyeDistance << " needed (use a larger portrait, or a closer crop scaled up)";
        return makeError(ErrorCode::InvalidArgument, os.str());
    }
    auto fapus = mpeg4::measureFapus(fps);
    if (!fapus) return makeError(ErrorCode::Degenerate, "the target face: " + fapus.error().message);
    t.fapus = *fapus;
    t.control = texture::neutralControlPoints(fps);
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const Point &p : fps.points()) {
        x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
    }
    t.faceBox = cv::Rect(cv::Point(static_cast<int>(x0), static_cast<int>(y0)),
                         cv::Point(static_cast<int>(std::ceil(x1)), static_cast<int>(std::ceil(y1))));
    t.region = regionOf(t.control, t.eyeDistance, size);
    return t;
}

Result<TargetFace> enrolTarget(const cv::Mat &image, face::FaceLandmarker &landmarker,
                               const EnrolOptions &options) {
    auto bgr = asBgr(image);
    if (!bgr) return bgr.error();
    std::vector<face::FaceBox> faces;
    double usedScale = 0;
    for (double s : options.detectScales) {
        faces = landmarker.detect(*bgr, {s});
        usedScale = s;
        if (!faces.empty()) break;
    }
    if (faces.empty()) {
        std::ostringstream os;
        os << "no face found in the target image (" << bgr->cols << "x" << bgr->rows << ", detector scales";
        for (double s : options.detectScales) os << " " << s;
        os << "); it needs a frontal face of at least about 80 px";
        return makeError(ErrorCode::NotFound, os.str());
    }
    std::size_t pick = 0;
    if (options.face) {
        if (*options.face < 0 || static_cast<std::size_t>(*options.face) >= faces.size()) {
            return makeError(ErrorCode::InvalidArgument,
                             "face " + std::to_string(*options.face) + " asked for, but " +
                                 std::to_string(faces.size()) + " face" + (faces.size() == 1 ? " was" : "s were") +
                                 " found (numbered from 0, largest first)");
        }
        pick = static_cast<std::size_t>(*options.face);
    }
    std::string others;
    if (faces.size() > 1) {
        std::ostringstream os;
        os << faces.size() << " faces found in the target image, face " << pick << " used (pick another with --face N):";
        for (std::size_t i = 0; i < faces.size(); ++i) os << " " << i << ": " << describeBox(faces[i].rect) << (i + 1 < faces.size() ? ";" : "");
        others = os.str();
    }
    mpeg4::IbugLandmarks lm = landmarker.fit(*bgr, faces[pick].rect);
    cv::Rect2d box = faces[pick].rect;
    double enlarged = 1.0;
    if (options.enlargeSmallFaces && options.minEyeDistance > 0) {
        const mpeg4::FeaturePoints found = mpeg4::fromIbug68(lm);
        const double iod = distance(found.at(3, 5), found.at(3, 6));
        const double k = options.enlargeTo * options.minEyeDistance / iod;
        if (iod > 0 && iod < options.minEyeDistance && k <= options.maxEnlarge) {
            // dlib fitted afresh on the enlarged picture: its points on a thumbnail are a few
            // pixels apart, and scaled up they would keep that error times k.
            // Even sides, as the daemon makes its portrait's (video sinks and MJPEG viewers
            // prefer them); the two factors then differ by under a pixel's worth.
            const cv::Size to(2 * static_cast<int>(std::lround(0.5 * k * bgr->cols)),
                              2 * static_cast<int>(std::lround(0.5 * k * bgr->rows)));
            const double kx = static_cast<double>(to.width) / bgr->cols, ky = static_cast<double>(to.height) / bgr->rows;
            cv::Mat big;
            cv::resize(*bgr, big, to, 0, 0, cv::INTER_CUBIC);
            *bgr = big;
            box = cv::Rect2d(box.x * kx, box.y * ky, box.width * kx, box.height * ky);
            lm = landmarker.fit(*bgr, box);
            enlarged = kx;
        }
    }
    auto t = enrolTarget(*bgr, mpeg4::fromIbug68(lm), options);
    if (!t) return t.error();
    t->enlarged = enlarged;
    t->faceBox = cv::Rect(box) & cv::Rect(cv::Point(0, 0), bgr->size());
    t->detectScale = usedScale;
    t->facesFound = static_cast<int>(faces.size());
    t->otherFaces = others;
    t->jaw.assign(lm.begin(), lm.begin() + 17);
    for (const int i : {43, 44, 46, 47, 37, 38, 40, 41}) t->lids.push_back(lm[static_cast<std::size_t>(i)]);
    t->landmarks = lm;
    return t;
}

std::string describeEnlarged(const TargetFace &t) {
    std::ostringstream os;
    os.precision(3);
    os << "its face has only " << t.eyeDistance / t.enlarged << " px between the pupils: the portrait was enlarged "
       << t.enlarged << "x to " << t.image.cols << "x" << t.image.rows << " (the avatar's size), so the face has "
       << t.eyeDistance << "; a larger portrait would be sharper";
    return os.str();
}

}  // namespace ftd::synth
