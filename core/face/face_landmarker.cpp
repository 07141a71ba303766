#include "core/face/face_landmarker.hpp"

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv/cv_image.h>

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace ftd::face {

struct FaceLandmarker::Impl {
    dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
    dlib::shape_predictor predictor;
};

FaceLandmarker::FaceLandmarker(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FaceLandmarker::FaceLandmarker(FaceLandmarker &&) noexcept = default;
FaceLandmarker &FaceLandmarker::operator=(FaceLandmarker &&) noexcept = default;
FaceLandmarker::~FaceLandmarker() = default;

Result<FaceLandmarker> FaceLandmarker::create(std::istream &in, const std::string &what) {
    auto impl = std::make_unique<Impl>();
    try {
        dlib::deserialize(impl->predictor, in);
    } catch (const std::exception &e) {
        std::string msg = e.what();
        if (const auto nl = msg.find('\n'); nl != std::string::npos) msg.resize(nl);
        return makeError(ErrorCode::ParseError,
                         what + ": not a dlib shape predictor (" + msg + ")");
    }
    if (impl->predictor.num_parts() != 68) {
        return makeError(ErrorCode::ParseError,
                         what + ": shape predictor has " +
                             std::to_string(impl->predictor.num_parts()) +
                             " parts, the 68-point iBUG model is needed");
    }
    return FaceLandmarker(std::move(impl));
}

namespace {
cv::Mat toGrey(const cv::Mat &image) {
    if (image.type() == CV_8UC1) return image;
    cv::Mat g;
    cv::cvtColor(image, g, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
    return g;
}
}  // namespace

std::vector<FaceBox> FaceLandmarker::detect(const cv::Mat &image, const DetectOptions &options) {
    cv::Mat grey = toGrey(image);
    const double s = std::clamp(options.scale, 0.05, 4.0);
    if (s != 1.0) {
        cv::resize(grey, grey, cv::Size(), s, s, s < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
    }
    if (!grey.isContinuous()) grey = grey.clone();
    dlib::cv_image<unsigned char> img(cvIplImage(grey));
    std::vector<std::pair<double, dlib::rectangle>> dets;
    impl_->detector(img, dets, 0.0);
    std::vector<FaceBox> out;
    for (const auto &[score, r] : dets) {
        FaceBox b;
        b.rect = cv::Rect2d(r.left() / s, r.top() / s, (r.width()) / s, (r.height()) / s);
        b.score = score;
        out.push_back(b);
    }
    std::sort(out.begin(), out.end(),
              [](const FaceBox &a, const FaceBox &b) { return a.rect.area() > b.rect.area(); });
    return out;
}

mpeg4::IbugLandmarks FaceLandmarker::fit(const cv::Mat &image, const cv::Rect2d &box) const {
    cv::Mat grey = toGrey(image);
    if (!grey.isContinuous()) grey = grey.clone();
    dlib::cv_image<unsigned char> img(cvIplImage(grey));
    const dlib::rectangle r(std::lround(box.x), std::lround(box.y),
                            std::lround(box.x + box.width) - 1,
                            std::lround(box.y + box.height) - 1);
    const dlib::full_object_detection shape = impl_->predictor(img, r);
    mpeg4::IbugLandmarks l;
    for (unsigned long i = 0; i < shape.num_parts() && i < l.size(); ++i) {
        l[i] = {static_cast<double>(shape.part(i).x()), static_cast<double>(shape.part(i).y())};
    }
    return l;
}

cv::Rect2d FaceLandmarker::boxFromLandmarks(const mpeg4::IbugLandmarks &l) {
    // dlib's HOG boxes are square, span the jaw's width and reach from about the brows to just
    // below the chin; rebuild that from the jaw line (0..16) and the brows (17..26).
    double minX = l[0].x, maxX = l[0].x, minY = l[19].y, maxY = l[8].y;
    for (std::size_t i = 0; i <= 16; ++i) {
        minX = std::min(minX, l[i].x);
        maxX = std::max(maxX, l[i].x);
        maxY = std::max(maxY, l[i].y);
    }
    for (std::size_t i = 17; i <= 26; ++i) minY = std::min(minY, l[i].y);
    const double cx = 0.5 * (minX + maxX), cy = 0.5 * (minY + maxY);
    const double side = std::max(maxX - minX, maxY - minY);
    return cv::Rect2d(cx - side / 2, cy - side / 2, side, side);
}

}  // namespace ftd::face
