#include "core/face/frontal_face_detector.hpp"

#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv/cv_image.h>

namespace ftd::face {

struct FrontalFaceDetector::Impl {
    dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
    std::vector<std::pair<double, dlib::rectangle>> dets;  // reused: a frame allocates less
};

FrontalFaceDetector::FrontalFaceDetector() : impl_(std::make_unique<Impl>()) {}
FrontalFaceDetector::FrontalFaceDetector(FrontalFaceDetector &&) noexcept = default;
FrontalFaceDetector &FrontalFaceDetector::operator=(FrontalFaceDetector &&) noexcept = default;
FrontalFaceDetector::~FrontalFaceDetector() = default;

std::vector<FrontalDetection> FrontalFaceDetector::detect(const cv::Mat &grey, double threshold) {
    CV_Assert(grey.type() == CV_8UC1 && grey.isContinuous());
    dlib::cv_image<unsigned char> img(cvIplImage(grey));
    impl_->dets.clear();
    impl_->detector(img, impl_->dets, threshold);
    std::vector<FrontalDetection> out;
    out.reserve(impl_->dets.size());
    for (const auto &[score, r] : impl_->dets) {
        out.push_back({score, cv::Rect(static_cast<int>(r.left()), static_cast<int>(r.top()),
                                       static_cast<int>(r.width()), static_cast<int>(r.height()))});
    }
    return out;
}

}  // namespace ftd::face
