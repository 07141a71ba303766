#pragma once
// dlib's HOG frontal face detector behind a header without dlib in it.
//
// It lives in a translation unit of its own because it is the one piece of the landmarker that is
// only third-party code: dlib's detector templates are compiled in it and nothing of ours runs
// there but the conversion of its boxes. The ASan build compiles this file without the
// sanitizers (core/CMakeLists.txt): instrumented, dlib's scanning was most of the CPU of every
// test of a real program and half of the landmarker's compile; uninstrumented it is checked as
// much as OpenCV or libsvm are (ASan still owns the heap, so an overflow from our code into what
// it allocates is still caught).

#include <memory>
#include <utility>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace ftd::face {

// One candidate face: dlib's score (its decision threshold is 0) and its box in the pixels of the
// picture searched.
struct FrontalDetection {
    double score = 0.0;
    cv::Rect box;
};

// Not thread-safe (dlib's detector keeps scratch); one per thread. Movable, not copyable.
class FrontalFaceDetector {
public:
    FrontalFaceDetector();
    FrontalFaceDetector(FrontalFaceDetector &&) noexcept;
    FrontalFaceDetector &operator=(FrontalFaceDetector &&) noexcept;
    ~FrontalFaceDetector();

    // The faces scoring at least `threshold` in `grey`, in dlib's order. Requires a continuous
    // 8-bit single-channel picture (the caller converts and copies).
    std::vector<FrontalDetection> detect(const cv::Mat &grey, double threshold);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace ftd::face
