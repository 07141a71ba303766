#pragma once
// FtdModel: a learnt facial texture driving model (the paper's offline result) and its file.
//
// It holds the performer's neutral geometry in the model crop (control points, the fixed
// triangulation, the face mask), the performer's neutral crop F_0, the eigenERI space (mean ratio
// image and basis), the SVR bank from FAPs to eigenERI coefficients, and training metadata.
//
// A localised model (regions non-empty; regions.hpp) has an eigenERI space and an SVR bank per
// region instead of one: each region's PCA is over its share of the ratio (its mask times the
// ERI), each region's SVRs see only its FAPs, and the blended ratio is the sum of the regions'
// reconstructions. finalise() folds the regions into `pca` (the means summed, the bases side by
// side), so that a coefficient vector, the ratio from it and everything built on `pca` (the
// transfer to another face) work the same for both kinds; only predictCoefficients() and
// projectCoefficients() go region by region.
//
// The .ftd file: "FTDMODEL" magic, u32 format version, u64 payload size, u32 CRC-32 of the
// payload, then the payload (little-endian). A global model is written as version 1 (readable
// by builds from before localised models), a localised one as version 2 (which those builds
// refuse, naming the version); this build reads both. Loading checks each in turn and every size field
// against the bytes left, and names the file and the reason on failure; nothing half-built is
// ever returned.
//
// Thread-safety: a loaded model is immutable; predict() may run concurrently.

#include <iosfwd>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "core/ftd/eri.hpp"
#include "core/ftd/face_geometry.hpp"
#include "core/ftd/pca.hpp"
#include "core/ftd/regressor.hpp"
#include "core/geometry/piecewise_affine.hpp"
#include "core/mpeg4/faps.hpp"

namespace ftd::texture {

constexpr char kModelMagic[8] = {'F', 'T', 'D', 'M', 'O', 'D', 'E', 'L'};
constexpr std::uint32_t kModelVersion = 2;        // the newest this build reads and writes
constexpr std::uint32_t kGlobalModelVersion = 1;  // what a global model is written as

// One region of a localised model.
struct RegionModel {
    std::string name;
    std::vector<int> faps;   // positions in mpeg4::kProductFaps, ascending: all its SVRs see
    cv::Mat weight;          // CV_32FC1 at ERI resolution, in [0,1]; the regions' weights sum to 1
    Pca pca;                 // over weight .* ERI on entries
    FapRegressor regressor;  // faps.size() inputs -> pca.components() outputs

    // Derived by FtdModel::finalise():
    std::vector<int> entries;       // the ERI-vector entries where weight > 0
    std::vector<float> entryWeight;  // the weight of each
    int offset = 0;                 // its first coefficient in the model's coefficient vector

    // Its share of an ERI vector (weight .* eri on entries).
    Eigen::VectorXf share(const float *eri) const;
};

struct FtdModel {
    CropLayout layout;
    std::vector<Point> neutralControl;           // crop coordinates, kControlCount points
    std::vector<geometry::Triangle> triangles;   // over neutralControl
    cv::Mat mask;                                // CV_32FC1, crop size, feathered
    cv::Mat neutralCrop;                         // F_0, CV_8UC3, crop size
    EriOptions eri;
    Pca pca;                                     // localised: derived from the regions
    FapRegressor regressor;                      // global only (empty when localised)
    std::vector<RegionModel> regions;            // empty: a global model
    std::string metadataJson;                    // clips, frames, components, CV scores, date

    bool localised() const { return !regions.empty(); }

    mpeg4::FeaturePoints neutralFps() const;     // the first 32 control points

    // Coefficients predicted from FAPs (out[pca.components()]).
    void predictCoefficients(const mpeg4::FapVector &faps, float *out) const;
    // The coefficients of an ERI vector (eriLayout().dims() values): its projection on the
    // eigenERIs (on each region's, localised), out[pca.components()]. The oracle's.
    void projectCoefficients(const float *eri, float *out) const;
    // The ratio image R' at crop resolution (CV_32FC3 or C1), 1 outside the face.
    cv::Mat ratioFromCoefficients(const float *coefficients) const;
    cv::Mat predictRatio(const mpeg4::FapVector &faps) const;

    const EriLayout &eriLayout() const;  // requires a model from load() or the trainer

    // Builds the derived state (the ERI layout; localised: the regions' entries and offsets and
    // the combined `pca`) after the fields above are set.
    void finalise();

private:
    std::shared_ptr<const EriLayout> layout_;
};

// Serialises the model (magic, version, size, checksum, payload).
std::string serialiseModel(const FtdModel &model);

// The .ftd envelope around a payload: magic, version, size and CRC-32 of `payload`, then the
// payload. serialiseModel() is this around the serialised fields; it is public so that tests and
// the fuzz target can hand parseModel() arbitrary payloads that pass the checksum.
std::string wrapModelPayload(std::string_view payload, std::uint32_t version = kGlobalModelVersion);
void writeModel(std::ostream &out, const FtdModel &model);

// The largest payload readModel() takes unless told otherwise. A model of 120 eigenERIs over
// a full-resolution colour crop is about 70 MB, so this leaves room and still refuses a wrong
// file (a disk image, a video) before it is read.
constexpr std::uint64_t kDefaultMaxModelBytes = std::uint64_t{512} << 20;

// `what` names the source (the file path) in error messages.
Result<FtdModel> parseModel(std::string_view bytes, const std::string &what);
// Reads the header first and refuses (InvalidArgument: "... larger than the N MB allowed") a
// payload size over `maxPayloadBytes` before reading any of it; then reads exactly that payload
// (a stream that goes on after it is refused too) and parses it. Memory: the payload once.
Result<FtdModel> readModel(std::istream &in, const std::string &what,
                           std::uint64_t maxPayloadBytes = kDefaultMaxModelBytes);

}  // namespace ftd::texture
