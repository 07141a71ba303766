#pragma once
// The texture report: does the learned texture show on the target, and only with the
// expression? (issue "the texture shows on the target"). For each frame the tool renders twice,
// FTD and geometry-only (the same warp without the ratio), and this measures, in the target's
// own geometry:
//  - texture: the mean |FTD - geometry| in grey levels (0-255 luminance), over the whole face
//    and per region (forehead, glabella, eyes, nasolabial, mouth, chin), frame by frame;
//  - the ratio actually applied, FTD / geometry where the geometry is not dark (> 16 grey
//    levels), its 5th and 95th percentiles per region (the dynamic range);
// and, against the performer's expression intensity per frame (the tool's measure: how far the
// FAPs are from rest), the mean texture on the 20% most expressive frames and on the 20%
// calmest, and their ratio. Written as texture.json and texture.png (texture per region and
// expression over time).
// Regions are drawn from the target's 32 FPs and its eye distance, so they follow any face.
// Not thread-safe.

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "core/mpeg4/feature_points.hpp"

namespace ftd::tools {

// The named regions of a face (8-bit masks of `size`): "face" (all of it, forehead included),
// then forehead, glabella, eyes, nasolabial, mouth, chin. `eyeDistance` in pixels.
std::vector<std::pair<std::string, cv::Mat>> faceRegions(const mpeg4::FeaturePoints &fps,
                                                         double eyeDistance, cv::Size size);

class TextureRecorder {
public:
    // `regions` as faceRegions() makes them (the first is the whole face).
    explicit TextureRecorder(std::vector<std::pair<std::string, cv::Mat>> regions);

    // One frame: the FTD and the geometry-only render (8-bit BGR, the regions' size) and the
    // performer's expression intensity (>= 0, any unit: only its order is used).
    void add(const cv::Mat &ftd, const cv::Mat &geometry, double expression);

    std::size_t frames() const { return expression_.size(); }
    // The summary: per region, texture on the expressive and calm fifths, their ratio, the
    // ratio's 5th/95th percentiles.
    nlohmann::json summary() const;
    // Writes texture.json and texture.png into `dir` (created if missing); returns the JSON.
    Result<nlohmann::json> write(const std::string &dir, const nlohmann::json &about) const;
    std::string table() const;

private:
    std::vector<std::pair<std::string, cv::Mat>> regions_;
    std::vector<double> expression_;
    std::vector<std::vector<double>> texture_;   // [region][frame]
    std::vector<std::vector<float>> ratioSample_;  // [region]: sampled applied ratios
};

}  // namespace ftd::tools
