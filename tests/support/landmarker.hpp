#pragma once
// The real dlib landmark model, loaded once per test process (it is 100 MB) and shared by the
// tests of that process. Requires FTD_DLIB_LANDMARKS; a load failure fails the test run.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "core/face/face_landmarker.hpp"

namespace ftd::test {

inline face::FaceLandmarker &sharedLandmarker() {
    static face::FaceLandmarker *lm = [] {
        std::ifstream in(FTD_DLIB_LANDMARKS, std::ios::binary);
        auto r = face::FaceLandmarker::create(in, FTD_DLIB_LANDMARKS);
        if (!r) {
            ADD_FAILURE() << r.error().message;
            std::abort();
        }
        return new face::FaceLandmarker(std::move(*r));  // lives for the process
    }();
    return *lm;
}

}  // namespace ftd::test
