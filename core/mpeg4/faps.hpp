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

// Retargeting the mouth by the face's size. MPEG-4 moves the jaw, the lips' heights and the
// corners' rise (the FAPs in MNS) in each face's own mouth-nose separation, which varies from
// face to face far more than the face's size does: 0.24-0.41 of the eye separation over the
// eight performers and seven portraits of ../shared/data, so a visitor with a long upper lip
// opened a short-lipped portrait's mouth about half as far, for its size, as their own. These
// are the FAPs `faps`, measured in the units `from` (the performer's neutral), rescaled so that
// applied in `to`'s units (applyFaps) they move the face `to` by the performer's movement times
// to.es / from.es: the MNS FAPs times (from.mns / from.es) / (to.mns / to.es), that factor held
// to 0.5-2 (a landmark fit gone wrong on one neutral must not double a mouth twice over). The
// other FAPs are returned unchanged: the lids keep IRISD (a blink shuts any eye), the brows
// ENS, the mouth's width MW. Units not all positive (not measured) leave the FAPs unchanged.
FapVector mnsByEyeSeparation(const FapVector &faps, const Fapus &from, const Fapus &to);

// The same for the FAPs in ENS (the brows' rise, the cheeks' lift, the nose's stretch): applied in
// `to`'s units they move the face `to` by the performer's movement times to.es / from.es, the ENS
// FAPs times (from.ens / from.es) / (to.ens / to.es) held to 0.5-2. A portrait whose eyes sit
// far above its nose for its size (the Mona Lisa: ENS's ratio to the performers' 1.3) raised its
// brows that much more than the visitor, for its size, in ENS. The other FAPs, and units not all
// positive, are returned unchanged. Pure.
FapVector ensByEyeSeparation(const FapVector &faps, const Fapus &from, const Fapus &to);

// Retargeting the lids by the face's size, where the portrait's eyes are the narrower. The lid
// FAPs (19-22) are in each face's own IRISD, its eye's opening, so a blink (1024) shuts any eye;
// but a visitor whose eyes are open wider, for their eye separation, than the portrait's moves
// the portrait's lids by less than their own for its size, (to.irisd / to.es) / (from.irisd /
// from.es) of it (the follow report's eye gain asked of the avatar's FPs: 0.64-1.01 on the 16
// of the 56 pairs of ../shared/data where it is so). Then the lid FAPs are rescaled so that
// applied in `to`'s units they move its lids by the performer's movement times to.es / from.es
// (the factor held to at most 2), and each eye's closing, upper lid down plus lower lid up, is
// held to 1024: the lids meet, a little earlier in the blink than the visitor's, and never
// pass. Where the portrait's eyes are the wider (the factor under 1) the FAPs stay in IRISD, or
// a blink would leave its eye open. The other FAPs, and units not all positive (not measured),
// are returned unchanged. Pure.
FapVector lidsByEyeSeparation(const FapVector &faps, const Fapus &from, const Fapus &to);

}  // namespace ftd::mpeg4
