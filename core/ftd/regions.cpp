#include "core/ftd/regions.hpp"

#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "core/ftd/face_geometry.hpp"
#include "core/mpeg4/fap_table.hpp"
#include "core/mpeg4/feature_points.hpp"

namespace ftd::texture {

const char *toString(RegionLayout layout) {
    return layout == RegionLayout::Local ? "local" : "global";
}

Result<RegionLayout> parseRegionLayout(const std::string &text) {
    if (text == "global") return RegionLayout::Global;
    if (text == "local") return RegionLayout::Local;
    return makeError(ErrorCode::InvalidArgument, "expected 'global' or 'local', got '" + text + "'");
}

namespace {

// The positions in kProductFaps of the FAPs of the MPEG-4 groups `groups`. A low-level FAP's
// group is the group of the FP it moves (3 open_jaw moves 2.1: group 2, jaw; 61 stretch_l_nose
// moves 9.1: group 9, nose).
std::vector<int> fapsOfGroups(std::initializer_list<int> groups) {
    std::vector<int> out;
    for (std::size_t i = 0; i < mpeg4::kProductFapCount; ++i) {
        const int g = mpeg4::kProductFps[mpeg4::kProductFapGeometry[i].fpIndex].group;
        for (int want : groups) {
            if (g == want) out.push_back(static_cast<int>(i));
        }
    }
    return out;
}

}  // namespace

const std::vector<RegionSpec> &localRegions() {
    static const std::vector<RegionSpec> regions = {
        {"forehead", fapsOfGroups({3, 4})},
        {"eyes", fapsOfGroups({3, 4, 8})},
        {"cheeks", fapsOfGroups({2, 3, 8, 9})},
        {"mouth", fapsOfGroups({2, 8, 9})},
    };
    return regions;
}

std::vector<cv::Mat> regionMasks(const std::vector<Point> &c, cv::Size cropSize, cv::Size eriSize,
                                 double featherSigma) {
    // Seeds per region (localRegions() order): control-point indices.
    std::vector<std::vector<std::size_t>> seeds(4);
    for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) {
        const int group = mpeg4::kProductFps[i].group;
        const int r = group == 4 ? 0 : group == 3 ? 1 : group == 9 ? 2 : 3;  // 2 and 8: the mouth
        seeds[static_cast<std::size_t>(r)].push_back(i);
    }
    for (std::size_t i = 0; i < kForeheadCount; ++i) seeds[0].push_back(mpeg4::kFpCount + i);
    for (std::size_t i = 0; i < kCheekCount; ++i) seeds[2].push_back(mpeg4::kFpCount + kForeheadCount + i);

    std::vector<cv::Mat> hard(seeds.size());
    for (cv::Mat &m : hard) m = cv::Mat::zeros(cropSize, CV_32FC1);
    for (int y = 0; y < cropSize.height; ++y) {
        for (int x = 0; x < cropSize.width; ++x) {
            double best = std::numeric_limits<double>::max();
            std::size_t label = 0;
            for (std::size_t r = 0; r < seeds.size(); ++r) {
                for (std::size_t i : seeds[r]) {
                    const double dx = c[i].x - x, dy = c[i].y - y, d = dx * dx + dy * dy;
                    if (d < best) best = d, label = r;
                }
            }
            hard[label].at<float>(y, x) = 1.0f;
        }
    }
    std::vector<cv::Mat> out(hard.size());
    cv::Mat sum = cv::Mat::zeros(eriSize, CV_32FC1);
    for (std::size_t r = 0; r < hard.size(); ++r) {
        if (featherSigma > 0) cv::GaussianBlur(hard[r], hard[r], cv::Size(), featherSigma, featherSigma, cv::BORDER_REPLICATE);
        cv::resize(hard[r], out[r], eriSize, 0, 0, cv::INTER_AREA);
        out[r].setTo(0, out[r] < kRegionMinWeight);
        sum += out[r];
    }
    for (cv::Mat &m : out) cv::divide(m, sum, m);
    return out;
}

}  // namespace ftd::texture
