#pragma once
// FAP extraction (the paper's formula (1): FAP = (FP' - FP) / FAPU, along each FAP's axis and
// positive direction, after head pose is removed) and its inverse, applying FAPs to a neutral
// face in that face's own FAPUs (synthesis step 4).
//
// Each of the 31 product FAPs moves one product FP along one image axis, and no (FP, axis) pair
// is shared, so apply and extract are exact inverses: extract(apply(f)) == f.

#include <array>

#include "core/common/result.hpp"
#include "core/mpeg4/fap_table.hpp"
#include "core/mpeg4/fapu.hpp"
#include "core/mpeg4/feature_points.hpp"

namespace ftd::mpeg4 {

// The 31 product FAP values in FAPU, in kProductFaps order. Doubles: rounding to the integers of
// a .fap file happens only when writing one.
using FapVector = std::array<double, kProductFapCount>;

// FAPs of a frame whose FPs are already in the neutral's pose (see removePose).
FapVector extractFaps(const FeaturePoints &posed, const FeaturePoints &neutral,
                      const Fapus &fapus);

// Convenience: removes pose first. Fails when the pose cannot be fitted.
Result<FapVector> extractFapsFromFrame(const FeaturePoints &frame, const FeaturePoints &neutral,
                                       const Fapus &fapus);

// The neutral face's FPs moved by the FAPs, in its own FAPUs. FPs no product FAP moves (pupils,
// eye corners, 9.15) stay where they are.
FeaturePoints applyFaps(const FeaturePoints &neutral, const Fapus &fapus, const FapVector &faps);

}  // namespace ftd::mpeg4
