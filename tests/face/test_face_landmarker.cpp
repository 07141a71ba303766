// The landmarker on the real clips and the real dlib model (label "data").
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "core/face/face_landmarker.hpp"
#include "core/mpeg4/fapu.hpp"
#include "core/mpeg4/ibug68.hpp"

using namespace ftd;

namespace {
face::FaceLandmarker &landmarker() {
    static face::FaceLandmarker *lm = [] {
        std::ifstream in(FTD_DLIB_LANDMARKS, std::ios::binary);
        auto r = face::FaceLandmarker::create(in, FTD_DLIB_LANDMARKS);
        if (!r) {
            ADD_FAILURE() << r.error().message;
            std::abort();
        }
        return new face::FaceLandmarker(std::move(*r));
    }();
    return *lm;
}
}  // namespace

TEST(FaceLandmarker, RejectsAStreamThatIsNotAModel) {
    std::istringstream junk("this is not a dlib model");
    auto r = face::FaceLandmarker::create(junk, "junk.dat");
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::ParseError);
    EXPECT_NE(r.error().message.find("junk.dat"), std::string::npos);
}

TEST(FaceLandmarker, FindsFrancksFaceAndAPlausibleShape) {
    cv::VideoCapture cap(std::string(FTD_DATA_DIR) + "/franck.mp4");
    ASSERT_TRUE(cap.isOpened());
    cv::Mat frame;
    ASSERT_TRUE(cap.read(frame));
    auto faces = landmarker().detect(frame);
    ASSERT_EQ(faces.size(), 1u);
    const auto lm = landmarker().fit(frame, faces[0].rect);
    const auto fps = mpeg4::fromIbug68(lm);
    auto fapus = mpeg4::measureFapus(fps);
    ASSERT_TRUE(fapus.ok()) << fapus.error().message;
    // A frontal face of about 100 px between the eyes in a 360x288 frame.
    EXPECT_GT(fapus->es * 1024, 40);
    EXPECT_LT(fapus->es * 1024, 150);
    // The box rebuilt from the landmarks is close to the detector's.
    const cv::Rect2d b = face::FaceLandmarker::boxFromLandmarks(lm);
    const double iou = (b & faces[0].rect).area() / (b | faces[0].rect).area();
    EXPECT_GT(iou, 0.6) << b << " vs " << faces[0].rect;
}

TEST(FaceLandmarker, FindsTheMonaLisa) {
    const cv::Mat img = cv::imread(std::string(FTD_DATA_DIR) + "/joconde.jpg");
    ASSERT_FALSE(img.empty());
    auto faces = landmarker().detect(img, {0.5});
    ASSERT_GE(faces.size(), 1u);
    EXPECT_GT(faces[0].rect.width, 100);
}
