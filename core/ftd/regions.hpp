#pragma once
// Localised FTD models (the paper's future work): the face split into regions, each with its own
// eigenERI space and SVR bank, driven only by the FAPs of its own region, and blended back into
// one ratio image by feathered masks that sum to 1.
//
// Why regions: one global eigenERI space mixes the mouth's and the brows' changes in the same
// components, so a component's SVR has to learn a law of all 31 FAPs, and under block hold-out
// beyond the first few components it predicts no better than the mean. A region's texture
// (forehead lines, crow's feet, nasolabial folds, chin dimpling) depends on the muscles under it,
// which MPEG-4 describes with the FAP groups of the FPs in and around it.
//
// The FAP subsets, by MPEG-4 FAP group (../shared/mpeg4/faps.tsv; the product has groups 2 jaw,
// chin and inner lip, 3 eyelids, 4 eyebrows, 8 outer lip and 9 nose, and no cheek group 5): a
// region's SVRs see the groups of the FPs in it and of the muscles that pull its skin from a
// neighbouring region, and nothing else:
//   forehead/brows  groups 4, 3: frontalis raises the brows and lines the forehead, corrugator
//                   squeezes them and folds the glabella; the lids open with the one and close
//                   with the other.
//   eyes            groups 3, 4, 8: the lids; the brows hood the upper lid; the lip corners of a
//                   smile (53, 54, 59, 60) raise the cheek into the lower lid, which brings the
//                   crow's feet and the lower-lid bulge (the cheek FAPs 41, 42 are not tracked).
//   nasolabial/     groups 2, 3, 8, 9: the lip corners deepen the nasolabial fold, the jaw (3)
//   cheeks          stretches the cheeks, the nose FAPs (61-64) are the fold's upper end and the
//                   wrinkles of disgust, the lower lids (21, 22) rise with the cheek.
//   mouth/chin      groups 2, 8, 9: the lips, the jaw and depress_chin (18) move all there is
//                   below the nose; the upper-lip raiser also wrinkles the nose.
// Measured (README, localised models): with each region on its own groups only (4 | 3, 4 |
// 2, 8, 9 | 2, 8) the block hold-out lost up to 0.6 dB against the global model (d14; franck
// 0.5 dB); with all 31 FAPs per region it matched the global model, so the split costs nothing
// and the lost information was the neighbours' muscles; these subsets recover it.
//
// Where a region is (in the model's neutral geometry): each pixel of the crop belongs to the
// region of its nearest seed point, a Voronoi partition over control points: the brows and the
// forehead points seed the forehead, the eye FPs the eyes, the nose FPs and the cheek points the
// cheeks, the lip and chin FPs the mouth. The partition's indicator images are feathered by one
// Gaussian and resized to the ERI resolution (both linear, so they still sum to 1), weights under
// 1% are dropped and the rest renormalised: each mask has a compact support and the masks sum to
// exactly 1 at every pixel.
//
// Pure functions, thread-safe.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "core/geometry/piecewise_affine.hpp"

namespace ftd::texture {

enum class RegionLayout {
    Global,  // one eigenERI space and SVR bank over the whole face, all 31 FAPs (the paper)
    Local,   // the four regions of localRegions()
};

const char *toString(RegionLayout layout);                       // "global", "local"
Result<RegionLayout> parseRegionLayout(const std::string &text);  // names the bad value

struct RegionSpec {
    std::string name;
    std::vector<int> faps;  // positions in mpeg4::kProductFaps, ascending
};

// forehead, eyes, cheeks, mouth (in that order; regionMasks() returns their masks in it).
const std::vector<RegionSpec> &localRegions();

// Weights below this share of a pixel are dropped (and the rest renormalised).
constexpr float kRegionMinWeight = 0.01f;
// The masks' default feather, in eye distances (TrainerOptions::regionFeather, the texture's
// gate per region).
constexpr double kRegionFeather = 0.1;

// The feathered masks of localRegions() at `eriSize` (CV_32FC1 each, in [0,1], summing to 1 at
// every pixel). `cropControl`: the neutral control points in crop coordinates (cropSize);
// `featherSigma` in crop pixels.
std::vector<cv::Mat> regionMasks(const std::vector<Point> &cropControl, cv::Size cropSize,
                                 cv::Size eriSize, double featherSigma);

}  // namespace ftd::texture
