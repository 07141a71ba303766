#pragma once
// The offline learning unit (the paper's steps 1-5): frames with their FPs are aligned to the
// performer's neutral face in the model crop, turned into FAPs and expression ratio images, and
// learnt as an eigenERI space with an SVR bank.
//
// Pure functions over in-memory frames; the caller decodes clips and finds landmarks.
// Not thread-safe to share an AlignedSet being built; a finished one is read-only.

#include <string>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "core/ftd/model.hpp"
#include "core/ftd/regions.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/mpeg4/feature_points.hpp"

namespace ftd::texture {

struct TrainingFrame {
    cv::Mat image;              // BGR, any size
    mpeg4::FeaturePoints fps;   // in image coordinates
    int index = 0;              // the frame number in its clip
};

struct TrainerOptions {
    CropLayout layout;
    EriOptions eri;
    double featherSigma = 3.0;  // px at crop resolution
    PcaOptions pca;
    RegressorOptions regressor;
    // Global: one eigenERI space and SVR bank (the paper). Local: one per region of
    // localRegions(), each with `pca` but at most regionMaxComponents eigenERIs (0: pca's own
    // limit), the grid search's time split between them; the masks feathered by regionFeather
    // eye distances.
    RegionLayout regions = RegionLayout::Global;
    int regionMaxComponents = 40;
    double regionFeather = kRegionFeather;
    // Each region's banks see all 31 FAPs instead of its own groups': a diagnostic, to tell what
    // the split into regions costs from what leaving out the other regions' FAPs costs.
    bool regionAllFaps = false;
};

// The performer's frames in the model geometry.
struct AlignedSet {
    FtdModel geometry;                // layout, control points, triangles, mask, neutral crop
    std::vector<cv::Mat> crops;       // each frame warped into the neutral geometry (CV_8UC3)
    std::vector<std::vector<Point>> cropShapes;  // each frame's control points, pose removed, crop coords
    Eigen::MatrixXd faps;             // N x 31, FAPU of the neutral
    std::vector<int> frameIndex;      // clip frame number of each row
    std::vector<int> clipOf;          // which clip each row came from (index into neutralCrops)
    std::vector<cv::Mat> neutralCrops;  // each clip's neutral F_0 in the model geometry
    int framesWithFlips = 0;          // frames where a warp triangle folded
};

// Aligns `frames` to `neutral`. Frames whose pose cannot be fitted are skipped. Fails when the
// neutral face is degenerate (FAPUs) or its geometry cannot be triangulated.
// With `into`, the frames (another clip, another neutral) are appended to an existing set,
// warped into that set's geometry: ratios stay relative to their own clip's neutral.
Result<AlignedSet> alignFrames(const TrainingFrame &neutral, const std::vector<TrainingFrame> &frames,
                               const TrainerOptions &options);
Result<void> appendFrames(AlignedSet &into, const TrainingFrame &neutral,
                          const std::vector<TrainingFrame> &frames);

// The ERI of every listed row (all when rows is empty), as an N x D matrix.
Eigen::MatrixXf eriMatrix(const AlignedSet &set, const EriLayout &layout, const std::vector<int> &rows);

struct TrainReport {
    int frames = 0;
    int components = 0;
    double variance = 0;          // share kept
    RegressorSearch search;       // localised: the first region's, with the CV scores averaged
    std::vector<RegressorSearch> regionSearch;  // localised: per region
    double seconds = 0;
};

// Learns PCA and the SVR bank on the listed rows (all when empty), or one of each per region
// (options.regions). The model is complete (finalised) and carries metadataJson as given.
Result<FtdModel> trainModel(const AlignedSet &set, const std::vector<int> &rows,
                            const TrainerOptions &options, TrainReport *report = nullptr);

// The same with explicit regions (a weight at ERI resolution and the FAP positions each): what
// trainModel() does for RegionLayout::Local with localRegions() and regionMasks(). The weights
// must sum to 1 on the ERI support.
Result<FtdModel> trainRegions(const AlignedSet &set, const std::vector<int> &rows, const TrainerOptions &options,
                              std::vector<RegionModel> regions, TrainReport *report = nullptr);

// Self-reenactment in the neutral geometry: the neutral crop times a ratio image, in [0,255].
cv::Mat applyRatio(const cv::Mat &neutralCrop, const cv::Mat &ratio);

// Quality inside a mask (weights > 0.5): PSNR over all channels, SSIM on luminance.
double maskedPsnr(const cv::Mat &a, const cv::Mat &b, const cv::Mat &mask);
double maskedSsim(const cv::Mat &a, const cv::Mat &b, const cv::Mat &mask);

}  // namespace ftd::texture
