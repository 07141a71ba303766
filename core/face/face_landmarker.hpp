#pragma once
// FaceLandmarker: dlib's HOG frontal face detector and its 68-point (iBUG) shape predictor, the
// landmark source of the offline learning, the target enrolment and the live tracker.
// dlib stays behind this header (pimpl): dlib headers cost a lot to compile and many files
// include this one.
//
// Thread-safety: not thread-safe (the HOG detector keeps scratch state); use one instance per
// thread. Instances are cheap to move; create() is expensive (it reads a 100 MB model).

#include <istream>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "core/mpeg4/ibug68.hpp"

namespace ftd::face {

struct FaceBox {
    cv::Rect2d rect;     // in the coordinates of the image given to detect()
    double score = 0.0;  // HOG detection confidence (higher is surer)
};

struct DetectOptions {
    // The detector runs on the image resized by this factor (0.05..4), which costs about its
    // square and finds faces down to 80 px / scale wide (above 1 for small faces). Boxes come
    // back in full-image coordinates.
    double scale = 1.0;
    // Boxes scoring at least this come back. dlib's own decision threshold is 0; a negative value
    // also returns weaker candidates, which is how a caller scores a region it already believes
    // holds a face (the live tracker re-checks its tracked box this way).
    double threshold = 0.0;
};

struct FitOptions {
    // dlib returns landmarks rounded to whole pixels of the image it fits, which on a face 150 px
    // wide is a visible jitter (an eyelid FAP moves by 1/IRISD per pixel). When the box is
    // narrower than this (px), the fit runs on a crop around it resampled (bilinear) so that the
    // box is this wide, and the landmarks come back with that sub-pixel resolution. 0 fits the
    // image as it is.
    double minBoxSide = 0.0;
};

class FaceLandmarker {
public:
    // Reads dlib's serialised shape_predictor (shape_predictor_68_face_landmarks.dat) from
    // `predictorModel`. Fails (ParseError) when the stream is not such a model; `what` names the
    // file in the message.
    static Result<FaceLandmarker> create(std::istream &predictorModel, const std::string &what);

    FaceLandmarker(FaceLandmarker &&) noexcept;
    FaceLandmarker &operator=(FaceLandmarker &&) noexcept;
    ~FaceLandmarker();

    // Faces in an 8-bit grey or BGR image, largest first.
    std::vector<FaceBox> detect(const cv::Mat &image, const DetectOptions &options = {});

    // The 68 landmarks of the face in `box` (image coordinates). The predictor depends on the box:
    // give it a stable one (see FINDINGS.md, pitfall 9).
    mpeg4::IbugLandmarks fit(const cv::Mat &image, const cv::Rect2d &box) const;
    mpeg4::IbugLandmarks fit(const cv::Mat &image, const cv::Rect2d &box,
                             const FitOptions &options) const;
    // The pixels fit(image, box, options) reads for an image of `imageSize`: the region around
    // the box it resamples, or the whole image when it fits the image as it is (the predictor's
    // feature pixels may then lie anywhere). A caller that prepares the image lazily (the
    // tracker's grey conversion) needs only these ready.
    static cv::Rect fitRegion(const cv::Rect2d &box, const FitOptions &options, cv::Size imageSize);

    // A box for fit() derived from landmarks of a previous frame, in the shape the HOG detector
    // would give for that face (used to track without detecting again).
    static cv::Rect2d boxFromLandmarks(const mpeg4::IbugLandmarks &landmarks);

    // The predictor's initial shape: the mean face of its training set, in the coordinates of a
    // unit detection box (0..1 across and down the box). It is where every fit starts, so the
    // reference for judging whether a fitted shape looks like a face at all.
    const mpeg4::IbugLandmarks &meanShape() const;

private:
    struct Impl;
    explicit FaceLandmarker(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace ftd::face
