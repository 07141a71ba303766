#include "core/ftd/model.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <istream>
#include <iterator>
#include <ostream>

#include "core/ftd/binary_io.hpp"

namespace ftd::texture {

mpeg4::FeaturePoints FtdModel::neutralFps() const {
    mpeg4::FeaturePoints f;
    for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) f[i] = neutralControl[i];
    return f;
}

Eigen::VectorXf RegionModel::share(const float *eri) const {
    Eigen::VectorXf v(static_cast<Eigen::Index>(entries.size()));
    for (std::size_t i = 0; i < entries.size(); ++i) v[static_cast<Eigen::Index>(i)] = entryWeight[i] * eri[entries[i]];
    return v;
}

void FtdModel::finalise() {
    layout_ = std::make_shared<const EriLayout>(mask, eri);
    if (regions.empty()) return;
    // The regions' entries, then the combined eigenERI space: R = sum over regions of
    // (mean_r + B_r c_r) placed on their entries.
    const EriLayout &l = *layout_;
    const int ch = l.channels();
    int k = 0;
    for (RegionModel &r : regions) {
        r.entries.clear();
        r.entryWeight.clear();
        for (std::size_t i = 0; i < l.pixels().size(); ++i) {
            const float w = r.weight.ptr<float>()[l.pixels()[i]];
            if (!(w > 0)) continue;
            for (int c = 0; c < ch; ++c) {
                r.entries.push_back(static_cast<int>(i) * ch + c);
                r.entryWeight.push_back(w);
            }
        }
        r.offset = k;
        k += r.pca.components();
    }
    // A region whose sizes do not match its entries (a bad file) leaves `pca` empty; parseModel()
    // refuses it before anyone uses the model.
    for (const RegionModel &r : regions) {
        if (r.pca.mean.size() != static_cast<Eigen::Index>(r.entries.size()) || r.pca.basis.rows() != r.pca.mean.size()) {
            pca = Pca{};
            return;
        }
    }
    const Eigen::Index d = l.dims();
    pca = Pca{};
    pca.mean = Eigen::VectorXf::Zero(d);
    pca.basis = Eigen::MatrixXf::Zero(d, k);
    pca.eigenvalues.resize(k);
    for (const RegionModel &r : regions) {
        for (std::size_t i = 0; i < r.entries.size(); ++i) {
            const auto e = static_cast<Eigen::Index>(r.entries[i]), ii = static_cast<Eigen::Index>(i);
            pca.mean[e] += r.pca.mean[ii];
            pca.basis.block(e, r.offset, 1, r.pca.components()) = r.pca.basis.row(ii);
        }
        pca.eigenvalues.segment(r.offset, r.pca.components()) = r.pca.eigenvalues;
        pca.totalVariance += r.pca.totalVariance;
    }
    double acc = 0;
    for (Eigen::Index j = 0; j < k; ++j) {
        acc += pca.eigenvalues[j];
        pca.cumulativeShare.push_back(pca.totalVariance > 0 ? acc / pca.totalVariance : 0.0);
    }
}

const EriLayout &FtdModel::eriLayout() const { return *layout_; }

void FtdModel::predictCoefficients(const mpeg4::FapVector &faps, float *out) const {
    if (regions.empty()) {
        regressor.predict(faps.data(), out);
        return;
    }
    double in[mpeg4::kProductFapCount];
    for (const RegionModel &r : regions) {
        for (std::size_t i = 0; i < r.faps.size(); ++i) in[i] = faps[static_cast<std::size_t>(r.faps[i])];
        r.regressor.predict(in, out + r.offset);
    }
}

void FtdModel::projectCoefficients(const float *eri, float *out) const {
    if (regions.empty()) {
        Eigen::Map<Eigen::VectorXf>(out, pca.components()) = pca.project(eri);
        return;
    }
    for (const RegionModel &r : regions) {
        const Eigen::VectorXf v = r.share(eri);
        Eigen::Map<Eigen::VectorXf>(out + r.offset, r.pca.components()) = r.pca.project(v.data());
    }
}

cv::Mat FtdModel::ratioFromCoefficients(const float *c) const {
    std::vector<float> v(static_cast<std::size_t>(pca.mean.size()));
    pca.reconstruct(c, v.data());
    return layout_->toCropImage(v.data(), mask);
}

cv::Mat FtdModel::predictRatio(const mpeg4::FapVector &faps) const {
    std::vector<float> c(static_cast<std::size_t>(pca.components()));
    predictCoefficients(faps, c.data());
    return ratioFromCoefficients(c.data());
}

namespace {

std::uint32_t crc(std::string_view s) {
    return static_cast<std::uint32_t>(
        ::crc32(0L, reinterpret_cast<const Bytef *>(s.data()), static_cast<uInt>(s.size())));
}

void writePca(BinaryWriter &w, const Pca &p) {
    w.vecf(p.mean);
    w.matf(p.basis);
    w.vec(p.eigenvalues);
    w.f64(p.totalVariance);
    w.u64(p.cumulativeShare.size());
    for (double v : p.cumulativeShare) w.f64(v);
}

Pca readPca(BinaryReader &r) {
    Pca p;
    p.mean = r.vecf();
    p.basis = r.matf();
    p.eigenvalues = r.vec();
    p.totalVariance = r.f64();
    const std::uint64_t ns = r.u64();
    if (r.ok() && ns > r.remaining() / 8) r.fail("variance table size absurd");
    for (std::uint64_t i = 0; r.ok() && i < ns; ++i) p.cumulativeShare.push_back(r.f64());
    return p;
}

// Version 2: after the ERI options, the region count (0: global, then the PCA and the SVR bank
// as in version 1), each region's name, FAPs, weight, PCA and SVR bank; then the metadata.
void writePayload(BinaryWriter &w, const FtdModel &m) {
    w.u32(static_cast<std::uint32_t>(m.layout.size.width));
    w.u32(static_cast<std::uint32_t>(m.layout.size.height));
    w.f64(m.layout.eyeCentreX);
    w.f64(m.layout.eyeCentreY);
    w.f64(m.layout.eyeSpacing);
    w.u64(m.neutralControl.size());
    for (const Point &p : m.neutralControl) {
        w.f64(p.x);
        w.f64(p.y);
    }
    w.u64(m.triangles.size());
    for (const auto &t : m.triangles) {
        for (int v : t) w.u32(static_cast<std::uint32_t>(v));
    }
    w.image(m.mask);
    w.image(m.neutralCrop);
    w.u32(m.eri.colour ? 1 : 0);
    w.f64(m.eri.scale);
    w.f64(m.eri.epsilon);
    w.f64(m.eri.minRatio);
    w.f64(m.eri.maxRatio);
    if (m.localised()) {
        w.u32(static_cast<std::uint32_t>(m.regions.size()));
        for (const RegionModel &r : m.regions) {
            w.str(r.name);
            w.u64(r.faps.size());
            for (int f : r.faps) w.u32(static_cast<std::uint32_t>(f));
            w.image(r.weight);
            writePca(w, r.pca);
            r.regressor.write(w);
        }
    } else {
        writePca(w, m.pca);
        m.regressor.write(w);
    }
    w.str(m.metadataJson);
}

}  // namespace

std::string wrapModelPayload(std::string_view payload, std::uint32_t version) {
    std::string out;
    BinaryWriter w(out);
    w.bytes(kModelMagic, sizeof kModelMagic);
    w.u32(version);
    w.u64(payload.size());
    w.u32(crc(payload));
    out += payload;
    return out;
}

std::string serialiseModel(const FtdModel &m) {
    std::string payload;
    BinaryWriter pw(payload);
    writePayload(pw, m);
    return wrapModelPayload(payload, m.localised() ? kModelVersion : kGlobalModelVersion);
}

void writeModel(std::ostream &out, const FtdModel &m) {
    const std::string s = serialiseModel(m);
    out.write(s.data(), static_cast<std::streamsize>(s.size()));
}

namespace {

// What is wrong with a localised model's regions, or "" (their sizes, their weights in [0,1]
// summing to 1 on the ERI support, each PCA over its entries, each bank from its FAPs).
std::string checkRegions(const std::vector<RegionModel> &regions, const EriLayout &l) {
    cv::Mat sum = cv::Mat::zeros(l.size(), CV_32FC1);
    for (const RegionModel &g : regions) {
        const std::string name = "region " + g.name + ": ";
        if (g.weight.size() != l.size() || g.weight.type() != CV_32FC1) return name + "weight size or type";
        if (!cv::checkRange(g.weight, true, nullptr, 0.0, 1.0 + 1e-6)) return name + "weight out of [0,1]";
        sum += g.weight;
        int n = 0;
        for (int p : l.pixels()) n += g.weight.ptr<float>()[p] > 0 ? l.channels() : 0;
        if (g.pca.mean.size() != n || g.pca.basis.rows() != n || g.pca.basis.cols() != g.pca.eigenvalues.size() ||
            g.pca.basis.cols() < 1) {
            return name + "eigenERI sizes (mean " + std::to_string(g.pca.mean.size()) + ", basis " +
                   std::to_string(g.pca.basis.rows()) + "x" + std::to_string(g.pca.basis.cols()) + ", " +
                   std::to_string(n) + " entries)";
        }
        if (g.regressor.inputs() != static_cast<int>(g.faps.size()) || g.regressor.outputs() != g.pca.components()) {
            return name + "SVR bank " + std::to_string(g.regressor.inputs()) + "->" + std::to_string(g.regressor.outputs()) +
                   " for " + std::to_string(g.faps.size()) + " FAPs and " + std::to_string(g.pca.components()) + " eigenERIs";
        }
    }
    for (int p : l.pixels()) {
        if (std::abs(sum.ptr<float>()[p] - 1.0f) > 1e-4f) return "the region weights do not sum to 1 on the ERI support";
    }
    return "";
}

}  // namespace

Result<FtdModel> parseModel(std::string_view bytes, const std::string &what) {
    auto bad = [&](const std::string &why) {
        return makeError(ErrorCode::ParseError, what + ": not a usable FTD model: " + why);
    };
    if (bytes.empty()) return bad("the file is empty");
    constexpr std::size_t kHeader = 8 + 4 + 8 + 4;
    if (bytes.size() < kHeader) return bad("truncated header (" + std::to_string(bytes.size()) + " bytes)");
    if (bytes.substr(0, 8) != std::string_view(kModelMagic, 8)) return bad("wrong magic (not an .ftd file)");
    BinaryReader h(bytes.substr(8, kHeader - 8));
    const std::uint32_t version = h.u32();
    const std::uint64_t size = h.u64();
    const std::uint32_t sum = h.u32();
    if (version != kGlobalModelVersion && version != kModelVersion) {
        return bad("format version " + std::to_string(version) + ", this build reads versions " +
                   std::to_string(kGlobalModelVersion) + " to " + std::to_string(kModelVersion));
    }
    const std::string_view payload = bytes.substr(kHeader);
    if (size != payload.size()) {
        return bad("payload size field says " + std::to_string(size) + " bytes, the file has " +
                   std::to_string(payload.size()) + (size > payload.size() ? " (truncated)" : ""));
    }
    if (crc(payload) != sum) return bad("checksum mismatch (the file is corrupt)");

    BinaryReader r(payload);
    FtdModel m;
    m.layout.size.width = static_cast<int>(r.u32());
    m.layout.size.height = static_cast<int>(r.u32());
    m.layout.eyeCentreX = r.f64();
    m.layout.eyeCentreY = r.f64();
    m.layout.eyeSpacing = r.f64();
    if (m.layout.size.width < 16 || m.layout.size.height < 16 || m.layout.size.width > 4096 ||
        m.layout.size.height > 4096) {
        r.fail("crop size " + std::to_string(m.layout.size.width) + "x" +
               std::to_string(m.layout.size.height) + " out of range");
    }
    const std::uint64_t nc = r.u64();
    if (nc != kControlCount) r.fail("control point count " + std::to_string(nc) + ", expected " + std::to_string(kControlCount));
    for (std::uint64_t i = 0; r.ok() && i < nc; ++i) {
        const double x = r.f64(), y = r.f64();
        m.neutralControl.push_back({x, y});
    }
    const std::uint64_t nt = r.u64();
    if (r.ok() && nt > r.remaining() / 12) r.fail("triangle count absurd");
    for (std::uint64_t i = 0; r.ok() && i < nt; ++i) {
        geometry::Triangle t{};
        for (int &v : t) {
            v = static_cast<int>(r.u32());
            if (static_cast<std::uint64_t>(v) >= nc) r.fail("triangle vertex out of range");
        }
        m.triangles.push_back(t);
    }
    m.mask = r.image();
    m.neutralCrop = r.image();
    if (r.ok() && (m.mask.size() != m.layout.size || m.mask.type() != CV_32FC1)) r.fail("mask size or type");
    if (r.ok() && (m.neutralCrop.size() != m.layout.size || m.neutralCrop.type() != CV_8UC3)) r.fail("neutral crop size or type");
    m.eri.colour = r.u32() != 0;
    m.eri.scale = r.f64();
    m.eri.epsilon = r.f64();
    m.eri.minRatio = r.f64();
    m.eri.maxRatio = r.f64();
    if (r.ok() && !(m.eri.scale > 0.05 && m.eri.scale <= 1.0)) r.fail("ERI scale out of range");
    const std::uint32_t regionCount = version == kGlobalModelVersion ? 0 : r.u32();
    if (version != kGlobalModelVersion && r.ok() && (regionCount < 1 || regionCount > 64)) {
        r.fail("region count " + std::to_string(regionCount) + " (a localised model has 1 to 64)");
    }
    if (regionCount == 0) {
        m.pca = readPca(r);
        auto reg = FapRegressor::read(r);
        if (r.ok() && !reg) return bad(reg.error().message);
        if (reg) m.regressor = std::move(*reg);
    }
    for (std::uint32_t i = 0; r.ok() && i < regionCount; ++i) {
        RegionModel g;
        g.name = r.str(256);
        const std::uint64_t nf = r.u64();
        if (r.ok() && (nf < 1 || nf > mpeg4::kProductFapCount)) r.fail("region " + g.name + ": FAP count " + std::to_string(nf));
        for (std::uint64_t j = 0; r.ok() && j < nf; ++j) {
            const std::uint32_t f = r.u32();
            if (f >= mpeg4::kProductFapCount || (!g.faps.empty() && static_cast<int>(f) <= g.faps.back())) {
                r.fail("region " + g.name + ": FAP position " + std::to_string(f) + " out of range or order");
            }
            g.faps.push_back(static_cast<int>(f));
        }
        g.weight = r.image();
        g.pca = readPca(r);
        auto reg = FapRegressor::read(r);
        if (r.ok() && !reg) return bad("region " + g.name + ": " + reg.error().message);
        if (reg) g.regressor = std::move(*reg);
        m.regions.push_back(std::move(g));
    }
    m.metadataJson = r.str();
    if (!r.ok()) return bad(r.error());
    if (r.remaining() != 0) return bad(std::to_string(r.remaining()) + " unexpected bytes at the end");
    if (m.localised()) {
        const EriLayout l(m.mask, m.eri);
        if (auto why = checkRegions(m.regions, l); !why.empty()) return bad(why);
    }
    m.finalise();
    if (m.pca.basis.rows() != m.pca.mean.size() || m.pca.basis.rows() != m.eriLayout().dims() ||
        m.pca.eigenvalues.size() != m.pca.basis.cols() ||
        (!m.localised() && (m.pca.basis.cols() != m.regressor.outputs() ||
                            m.regressor.inputs() != static_cast<int>(mpeg4::kProductFapCount)))) {
        return bad("inconsistent sizes (ERI dims " + std::to_string(m.eriLayout().dims()) +
                   ", basis " + std::to_string(m.pca.basis.rows()) + "x" +
                   std::to_string(m.pca.basis.cols()) + ", regressor " +
                   std::to_string(m.regressor.inputs()) + "->" + std::to_string(m.regressor.outputs()) + ")");
    }
    return m;
}

Result<FtdModel> readModel(std::istream &in, const std::string &what, std::uint64_t maxPayloadBytes) {
    constexpr std::size_t kHeader = 8 + 4 + 8 + 4;
    std::string bytes(kHeader, '\0');
    in.read(bytes.data(), static_cast<std::streamsize>(kHeader));
    bytes.resize(static_cast<std::size_t>(in.gcount()));
    if (in.bad()) return makeError(ErrorCode::IoError, what + ": read failed");
    // Anything that is not a whole header of this format is parseModel()'s to explain.
    if (bytes.size() < kHeader || bytes.compare(0, 8, kModelMagic, 8) != 0) return parseModel(bytes, what);
    BinaryReader h(std::string_view(bytes).substr(12, 8));
    const std::uint64_t size = h.u64();
    if (size > maxPayloadBytes) {
        return makeError(ErrorCode::InvalidArgument,
                         what + ": the model's header says its payload is " + std::to_string(size) +
                             " bytes, larger than the " + std::to_string(maxPayloadBytes >> 20) +
                             " MB allowed");
    }
    // In slices: a header that claims more than the file holds costs what the file holds.
    std::uint64_t got = 0;
    while (got < size && in) {
        const std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(size - got, 1u << 20));
        const std::size_t at = bytes.size();
        bytes.resize(at + want);
        in.read(bytes.data() + at, static_cast<std::streamsize>(want));
        bytes.resize(at + static_cast<std::size_t>(in.gcount()));
        got += static_cast<std::uint64_t>(in.gcount());
    }
    if (in.bad()) return makeError(ErrorCode::IoError, what + ": read failed");
    if (got == size && in.peek() != std::char_traits<char>::eof()) {
        return makeError(ErrorCode::ParseError, what + ": not a usable FTD model: the file goes on after the " +
                                                    std::to_string(size) + " bytes of payload its header declares");
    }
    return parseModel(bytes, what);
}

}  // namespace ftd::texture
