#pragma once
// A hand-placed frontal neutral face (image coordinates, about 100 px between the pupils) whose
// FAPUs can be checked by hand: IRISD 10/1024, ES 100/1024, ENS 60/1024, MNS 20/1024, MW 60/1024.

#include "core/mpeg4/feature_points.hpp"

namespace ftd::test {

inline mpeg4::FeaturePoints syntheticNeutralFace() {
    mpeg4::FeaturePoints f;
    // Eyes: the face's left eye is on the image's right (x = 250), its right eye at x = 150.
    f.at(3, 5) = {250, 200};   // left pupil
    f.at(3, 6) = {150, 200};   // right pupil
    f.at(3, 1) = {250, 195};   // left upper eyelid
    f.at(3, 3) = {250, 205};   // left lower eyelid
    f.at(3, 2) = {150, 195};
    f.at(3, 4) = {150, 205};
    f.at(3, 7) = {275, 200};   // left outer corner
    f.at(3, 11) = {225, 200};  // left inner corner
    f.at(3, 8) = {125, 200};
    f.at(3, 12) = {175, 200};
    // Brows 25 px above the eyes.
    f.at(4, 1) = {225, 175};
    f.at(4, 3) = {250, 170};
    f.at(4, 5) = {275, 175};
    f.at(4, 2) = {175, 175};
    f.at(4, 4) = {150, 170};
    f.at(4, 6) = {125, 175};
    // Nose: 9.15 60 px below the pupils.
    f.at(9, 15) = {200, 260};
    f.at(9, 3) = {200, 250};
    f.at(9, 1) = {215, 255};
    f.at(9, 2) = {185, 255};
    // Mouth: inner lip 2.2 20 px below 9.15, corners 60 px apart.
    f.at(2, 2) = {200, 280};
    f.at(2, 3) = {200, 282};
    f.at(8, 1) = {200, 274};
    f.at(8, 2) = {200, 290};
    f.at(8, 3) = {230, 281};
    f.at(8, 4) = {170, 281};
    f.at(8, 5) = {215, 276};
    f.at(8, 6) = {185, 276};
    f.at(8, 7) = {215, 288};
    f.at(8, 8) = {185, 288};
    f.at(2, 1) = {200, 330};   // chin
    f.at(2, 10) = {200, 317};
    return f;
}

}  // namespace ftd::test
