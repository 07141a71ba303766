#include "core/face/face_landmarker.hpp"

#include <sys/mman.h>

#include <dlib/image_processing/shape_predictor.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <utility>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "core/face/frontal_face_detector.hpp"
#include "core/face/linear_resample.hpp"

namespace ftd::face {

namespace {

// A cascade's leaves in one block, on 2 MB pages where the kernel gives them (transparent huge
// pages, madvise mode on Debian): a fit reads one leaf in each of 5000 trees spread over 43 MB,
// and with 4 kB pages nearly each of those reads also missed the TLB. Only whole 2 MB pages
// are asked for, so the tail of a block costs no more memory than its floats.
struct LeafStore {
    float *data = nullptr;
    LeafStore() = default;
    LeafStore(LeafStore &&o) noexcept : data(std::exchange(o.data, nullptr)) {}
    LeafStore &operator=(LeafStore &&o) noexcept {
        std::swap(data, o.data);
        return *this;
    }
    ~LeafStore() { std::free(data); }
    void allocate(std::size_t floats) {
        constexpr std::size_t kHuge = std::size_t{2} << 20, kPage = 4096;
        const std::size_t bytes = std::max<std::size_t>(kPage, (floats * sizeof(float) + kPage - 1) / kPage * kPage);
        void *p = nullptr;
        if (posix_memalign(&p, kHuge, bytes) != 0) throw std::bad_alloc();
        data = static_cast<float *>(p);
        if (bytes >= kHuge) (void)madvise(data, bytes / kHuge * kHuge, MADV_HUGEPAGE);  // a hint
    }
};

struct Cascade {
    std::vector<unsigned long> anchor;            // dlib's anchor_idx[iter]
    std::vector<dlib::vector<float, 2>> deltas;   // dlib's deltas[iter]
    std::vector<dlib::impl::split_feature> splits;  // every tree's splits, tree after tree
    std::vector<std::size_t> splitBegin;          // per tree, + one past the end
    std::vector<std::size_t> leafBegin;           // per tree: its first leaf's index in leaves
    LeafStore leaves;                             // leaf after leaf, dim floats each
};

// The pixels a fit reads: an 8-bit grey cv::Mat as it is, or a LinearResample of one (the scaled
// crop's pixels computed only where the predictor reads them).
struct MatPixels {
    const cv::Mat &m;
    int cols() const { return m.cols; }
    int rows() const { return m.rows; }
    std::uint8_t at(int x, int y) const { return m.ptr<std::uint8_t>(y)[x]; }
};

// dlib::impl::extract_feature_pixel_values with the image read through a pixel source: the
// same transforms, the same rounding to a pixel, 0 outside the image.
template <typename Pixels>
void featurePixelValues(const Pixels &img, const dlib::rectangle &rect, const dlib::matrix<float, 0, 1> &current,
                        const dlib::matrix<float, 0, 1> &reference, const std::vector<unsigned long> &anchor,
                        const std::vector<dlib::vector<float, 2>> &deltas, std::vector<float> &values) {
    const dlib::matrix<float, 2, 2> tform =
        dlib::matrix_cast<float>(dlib::impl::find_tform_between_shapes(reference, current).get_m());
    const dlib::point_transform_affine toImage = dlib::impl::unnormalizing_tform(rect);
    const dlib::rectangle area(0, 0, img.cols() - 1, img.rows() - 1);
    values.resize(deltas.size());
    for (std::size_t i = 0; i < values.size(); ++i) {
        const dlib::point p = toImage(tform * deltas[i] + dlib::impl::location(current, anchor[i]));
        values[i] = area.contains(p) ? static_cast<float>(img.at(static_cast<int>(p.x()), static_cast<int>(p.y()))) : 0.0f;
    }
}

// dlib's shape_predictor evaluated the same way, in another memory layout. dlib keeps each of
// the 68-point model's 5000 trees' 16 leaves (136 floats each, 43 MB in all) in its own heap
// block and walks one tree, then adds its leaf, then the next: a fit is ~5000 dependent DRAM
// misses, which made it most of the tracker's CPU (benchmarks/README.md). Here a cascade's
// trees are walked first (they all read the same feature pixels), then their leaves, stored in
// one array, are summed in the same order with the next ones prefetched. Every arithmetic
// operation is dlib's, in dlib's order, so the landmarks are dlib's to the bit (the data tests
// compare the two on real frames).
struct Predictor {
    dlib::matrix<float, 0, 1> initial;
    std::vector<Cascade> cascades;
    long dim = 0;
    // Scratch of one fit (FaceLandmarker is not thread-safe).
    mutable std::vector<float> pixels;
    mutable std::vector<std::size_t> leafOf;

    // Reads dlib's serialised shape_predictor (version 1: initial shape, forests, anchors,
    // deltas), converting one cascade at a time so that the model is never held twice.
    void read(std::istream &in) {
        int version = 0;
        dlib::deserialize(version, in);
        if (version != 1) {
            throw dlib::serialization_error("Unexpected version found while deserializing dlib::shape_predictor.");
        }
        dlib::deserialize(initial, in);
        dim = initial.size();
        if (dim <= 0 || dim % 2 != 0) throw dlib::serialization_error("an initial shape of " + std::to_string(dim) + " values");
        // dlib writes the forests as a vector (its size, then each cascade's vector of trees):
        // read one cascade's trees at a time, so the model is never in memory twice.
        unsigned long count = 0;
        dlib::deserialize(count, in);
        if (count > 1000) throw dlib::serialization_error("implausibly many cascades");
        cascades.resize(count);
        const std::size_t d = static_cast<std::size_t>(dim);
        std::vector<dlib::impl::regression_tree> forest;
        for (Cascade &k : cascades) {
            dlib::deserialize(forest, in);
            std::size_t leafCount = 0;
            for (const auto &tree : forest) leafCount += tree.leaf_values.size();
            k.leaves.allocate(leafCount * d);
            float *next = k.leaves.data;
            std::size_t leaves = 0;
            for (const auto &tree : forest) {
                if (tree.leaf_values.size() != tree.splits.size() + 1) {
                    throw dlib::serialization_error("a regression tree whose leaves do not match its splits");
                }
                k.splitBegin.push_back(k.splits.size());
                k.leafBegin.push_back(leaves);
                for (const auto &sp : tree.splits) k.splits.push_back(sp);
                for (const auto &leaf : tree.leaf_values) {
                    if (leaf.size() != dim) throw dlib::serialization_error("a leaf of the wrong size");
                    std::copy(&leaf(0), &leaf(0) + dim, next);
                    next += d;
                    ++leaves;
                }
            }
            k.splitBegin.push_back(k.splits.size());
        }
        std::vector<dlib::impl::regression_tree>().swap(forest);
        std::vector<std::vector<unsigned long>> anchors;
        std::vector<std::vector<dlib::vector<float, 2>>> deltas;
        dlib::deserialize(anchors, in);
        dlib::deserialize(deltas, in);
        if (anchors.size() != cascades.size() || deltas.size() != cascades.size()) {
            throw dlib::serialization_error("anchors and deltas do not match the cascades");
        }
        for (std::size_t c = 0; c < cascades.size(); ++c) {
            if (anchors[c].size() != deltas[c].size()) throw dlib::serialization_error("anchors and deltas differ in size");
            cascades[c].anchor = std::move(anchors[c]);
            cascades[c].deltas = std::move(deltas[c]);
            for (const auto &sp : cascades[c].splits) {
                if (sp.idx1 >= cascades[c].deltas.size() || sp.idx2 >= cascades[c].deltas.size()) {
                    throw dlib::serialization_error("a split reading a feature pixel that does not exist");
                }
            }
        }
    }

    std::size_t parts() const { return static_cast<std::size_t>(dim / 2); }

    // dlib::shape_predictor::operator()(img, rect), landmarks rounded as dlib rounds them.
    template <typename Pixels>
    std::vector<dlib::point> operator()(const Pixels &img, const dlib::rectangle &rect) const {
        dlib::matrix<float, 0, 1> shape = initial;
        for (const Cascade &k : cascades) {
            featurePixelValues(img, rect, shape, initial, k.anchor, k.deltas, pixels);
            const std::size_t trees = k.leafBegin.size();
            leafOf.resize(trees);
            const float *px = pixels.data();
            for (std::size_t t = 0; t < trees; ++t) {
                const dlib::impl::split_feature *sp = k.splits.data() + k.splitBegin[t];
                const std::size_t n = k.splitBegin[t + 1] - k.splitBegin[t];
                std::size_t i = 0;
                while (i < n) {
                    if (px[sp[i].idx1] - px[sp[i].idx2] > sp[i].thresh) {
                        i = 2 * i + 1;
                    } else {
                        i = 2 * i + 2;
                    }
                }
                leafOf[t] = k.leafBegin[t] + (i - n);
            }
            float *out = &shape(0);
            const std::size_t d = static_cast<std::size_t>(dim);
            constexpr std::size_t kAhead = 8;
            for (std::size_t t = 0; t < trees && t < kAhead; ++t) {
                for (std::size_t b = 0; b < d; b += 16) __builtin_prefetch(k.leaves.data + leafOf[t] * d + b);
            }
            for (std::size_t t = 0; t < trees; ++t) {
                if (t + kAhead < trees) {
                    const float *next = k.leaves.data + leafOf[t + kAhead] * d;
                    for (std::size_t b = 0; b < d; b += 16) __builtin_prefetch(next + b);
                }
                const float *leaf = k.leaves.data + leafOf[t] * d;
                for (std::size_t j = 0; j < d; ++j) out[j] += leaf[j];
            }
        }
        const dlib::point_transform_affine toImage = dlib::impl::unnormalizing_tform(rect);
        std::vector<dlib::point> out(parts());
        for (std::size_t i = 0; i < out.size(); ++i) out[i] = toImage(dlib::impl::location(shape, i));
        return out;
    }
};

}  // namespace

struct FaceLandmarker::Impl {
    FrontalFaceDetector detector;
    Predictor predictor;
    mpeg4::IbugLandmarks meanShape{};
    // Per-call scratch, reused so that a frame allocates nothing (FaceLandmarker is not
    // thread-safe anyway).
    cv::Mat detectGrey, detectScaled, fitGrey;
    LinearResample fitCrop;
};

FaceLandmarker::FaceLandmarker(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FaceLandmarker::FaceLandmarker(FaceLandmarker &&) noexcept = default;
FaceLandmarker &FaceLandmarker::operator=(FaceLandmarker &&) noexcept = default;
FaceLandmarker::~FaceLandmarker() = default;

Result<FaceLandmarker> FaceLandmarker::create(std::istream &in, const std::string &what) {
    auto impl = std::make_unique<Impl>();
    try {
        impl->predictor.read(in);
    } catch (const std::exception &e) {
        std::string msg = e.what();
        if (const auto nl = msg.find('\n'); nl != std::string::npos) msg.resize(nl);
        return makeError(ErrorCode::ParseError,
                         what + ": not a dlib shape predictor (" + msg + ")");
    }
    if (impl->predictor.parts() != 68) {
        return makeError(ErrorCode::ParseError,
                         what + ": shape predictor has " +
                             std::to_string(impl->predictor.parts()) +
                             " parts, the 68-point iBUG model is needed");
    }
    // The predictor's initial shape is where every fit starts: the mean face.
    const dlib::matrix<float, 0, 1> &initial = impl->predictor.initial;
    for (long i = 0; i < 68; ++i) {
        impl->meanShape[static_cast<std::size_t>(i)] = {initial(2 * i), initial(2 * i + 1)};
    }
    return FaceLandmarker(std::move(impl));
}

namespace {
// `image` itself when it is grey, else its grey version in `scratch`.
const cv::Mat &toGrey(const cv::Mat &image, cv::Mat &scratch) {
    if (image.type() == CV_8UC1) return image;
    cv::cvtColor(image, scratch, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
    return scratch;
}
}  // namespace

std::vector<FaceBox> FaceLandmarker::detect(const cv::Mat &image, const DetectOptions &options) {
    const double s = std::clamp(options.scale, 0.05, 4.0);
    // A picture that scales to less than a pixel holds no face (and cv::resize throws on it).
    // (cvRound: the size cv::resize computes from the factor.)
    if (image.empty() || cvRound(image.cols * s) < 1 || cvRound(image.rows * s) < 1) return {};
    cv::Mat grey = toGrey(image, impl_->detectGrey);
    if (s != 1.0) {
        cv::resize(grey, impl_->detectScaled, cv::Size(), s, s, s < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
        grey = impl_->detectScaled;
    }
    if (!grey.isContinuous()) grey = grey.clone();
    std::vector<FaceBox> out;
    for (const FrontalDetection &d : impl_->detector.detect(grey, options.threshold)) {
        FaceBox b;
        b.rect = cv::Rect2d(d.box.x / s, d.box.y / s, d.box.width / s, d.box.height / s);
        b.score = d.score;
        out.push_back(b);
    }
    std::sort(out.begin(), out.end(),
              [](const FaceBox &a, const FaceBox &b) { return a.rect.area() > b.rect.area(); });
    return out;
}

namespace {
// The predictor's landmarks for `box` (image coordinates) in `img`, as dlib returns them.
template <typename Pixels>
mpeg4::IbugLandmarks fitOn(const Predictor &predictor, const Pixels &img, const cv::Rect2d &box) {
    const dlib::rectangle r(std::lround(box.x), std::lround(box.y),
                            std::lround(box.x + box.width) - 1,
                            std::lround(box.y + box.height) - 1);
    const std::vector<dlib::point> parts = predictor(img, r);
    mpeg4::IbugLandmarks l;
    for (std::size_t i = 0; i < parts.size() && i < l.size(); ++i) {
        l[i] = {static_cast<double>(parts[i].x()), static_cast<double>(parts[i].y())};
    }
    return l;
}
}  // namespace

mpeg4::IbugLandmarks FaceLandmarker::fit(const cv::Mat &image, const cv::Rect2d &box) const {
    return fitOn(impl_->predictor, MatPixels{toGrey(image, impl_->fitGrey)}, box);
}

const mpeg4::IbugLandmarks &FaceLandmarker::meanShape() const { return impl_->meanShape; }

namespace {
// The region around `box` a resampled fit reads; empty when the fit runs on the image as it is.
cv::Rect resampledRegion(const cv::Rect2d &box, const FitOptions &options, cv::Size imageSize) {
    if (!(options.minBoxSide > box.width) || !(box.width > 0.0)) return {};
    // The predictor reads pixels a little beyond the box (the chin sits at 1.07 box heights): on
    // franck and d18, crops with a margin of 0.3 box on each side gave exactly the landmarks of
    // the whole frame, 0.2 did not. 0.35 keeps a safety margin.
    const double m = 0.35 * box.width;
    const cv::Rect region = cv::Rect(cv::Point(static_cast<int>(std::floor(box.x - m)),
                                               static_cast<int>(std::floor(box.y - m))),
                                     cv::Point(static_cast<int>(std::ceil(box.x + box.width + m)),
                                               static_cast<int>(std::ceil(box.y + box.height + m)))) &
                            cv::Rect(cv::Point(0, 0), imageSize);
    if (region.width < 2 || region.height < 2) return {};
    return region;
}
}  // namespace

cv::Rect FaceLandmarker::fitRegion(const cv::Rect2d &box, const FitOptions &options, cv::Size imageSize) {
    const cv::Rect r = resampledRegion(box, options, imageSize);
    return r.empty() ? cv::Rect(cv::Point(0, 0), imageSize) : r;
}

mpeg4::IbugLandmarks FaceLandmarker::fit(const cv::Mat &image, const cv::Rect2d &box,
                                         const FitOptions &options) const {
    const cv::Rect region = resampledRegion(box, options, image.size());
    if (region.empty()) return fit(image, box);
    const cv::Mat &grey = toGrey(image, impl_->fitGrey);
    const double s = options.minBoxSide / box.width;
    // The crop as cv::resize(grey(region), crop, cv::Size(), s, s, cv::INTER_LINEAR) would
    // resample it, but only the pixels the predictor reads (linear_resample.hpp).
    LinearResample &crop = impl_->fitCrop;
    crop.assign(grey(region), s);
    // Pixel centres: crop pixel j samples region pixel (j + 0.5) / s - 0.5.
    const auto toCrop = [&](double v, int origin) { return (v - origin + 0.5) * s - 0.5; };
    const auto fromCrop = [&](double v, int origin) { return (v + 0.5) / s - 0.5 + origin; };
    const cv::Rect2d inCrop(toCrop(box.x, region.x), toCrop(box.y, region.y), box.width * s,
                            box.height * s);
    mpeg4::IbugLandmarks l = fitOn(impl_->predictor, crop, inCrop);
    for (Point &p : l) p = {fromCrop(p.x, region.x), fromCrop(p.y, region.y)};
    return l;
}

cv::Rect2d FaceLandmarker::boxFromLandmarks(const mpeg4::IbugLandmarks &l) {
    // dlib's HOG boxes are square, span the jaw's width and reach from about the brows to just
    // below the chin; rebuild that from the jaw line (0..16) and the brows (17..26).
    double minX = l[0].x, maxX = l[0].x, minY = l[19].y, maxY = l[8].y;
    for (std::size_t i = 0; i <= 16; ++i) {
        minX = std::min(minX, l[i].x);
        maxX = std::max(maxX, l[i].x);
        maxY = std::max(maxY, l[i].y);
    }
    for (std::size_t i = 17; i <= 26; ++i) minY = std::min(minY, l[i].y);
    const double cx = 0.5 * (minX + maxX), cy = 0.5 * (minY + maxY);
    const double side = std::max(maxX - minX, maxY - minY);
    return cv::Rect2d(cx - side / 2, cy - side / 2, side, side);
}

}  // namespace ftd::face
