#pragma once
// Facial animation parameter units of one neutral face (shared/mpeg4/README.md): each distance
// measured on the neutral FPs, divided by 1024; AU is 1e-5 rad. This project uses the README's
// definitions exactly (IRISD on the left eye, MNS to 2.2), where implementations differ.

#include "core/common/result.hpp"
#include "core/mpeg4/fap_table.hpp"
#include "core/mpeg4/feature_points.hpp"

namespace ftd::mpeg4 {

struct Fapus {
    double irisd = 0.0;  // (3.3.y - 3.1.y) / 1024 in image coordinates: upper to lower eyelid
    double es = 0.0;     // (3.5.x - 3.6.x) / 1024: pupil to pupil
    double ens = 0.0;    // (9.15.y - 3.5.y) / 1024: eye to nose
    double mns = 0.0;    // (2.2.y - 9.15.y) / 1024: nose to mouth
    double mw = 0.0;     // (8.3.x - 8.4.x) / 1024: mouth width
    static constexpr double kAu = 1e-5;  // radians

    // The size of one unit of `unit` in pixels (radians for AU). Requires unit != None.
    double of(Fapu unit) const;
};

// Measures the FAPUs on a neutral face. Fails (Degenerate, naming the distance) when any
// distance is zero, negative or not finite: a face seen upside down, mirrored, or a closed eye.
Result<Fapus> measureFapus(const FeaturePoints &neutral);

}  // namespace ftd::mpeg4
