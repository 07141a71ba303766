#include "core/synth/response.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <utility>
#include <vector>

#include "core/face/face_features.hpp"
#include "core/mpeg4/fap_table.hpp"
#include "core/synth/synthesizer.hpp"

namespace ftd::synth {

namespace {

constexpr std::array<const char *, kResponseGroupCount> kNames = {
    "brows", "mouth_width", "mouth_corners", "lips_apart", "jaw", "lids_raised"};

// The index of a FAP (by its MPEG-4 number) in a FapVector; every FAP named here is a product one.
std::size_t slot(int fap) {
    return *mpeg4::productFapIndex(fap);
}

struct GroupFaps {
    ResponseGroup group;
    std::initializer_list<int> faps;
    bool negativeOnly = false;  // scaled only where negative (the lids: raised, not closing)
};
const GroupFaps kGroups[] = {
    {ResponseGroup::Brows, {31, 32, 33, 34, 35, 36}},
    {ResponseGroup::MouthWidth, {53, 54}},
    {ResponseGroup::MouthCorners, {59, 60}},
    {ResponseGroup::LipsApart, {4, 5, 51, 52, 55, 56, 57, 58}},
    {ResponseGroup::Jaw, {3}},
    {ResponseGroup::LidsRaised, {19, 20}, true},
};

// A probe: FAP values (fractions of their FAPU, so 0.15 = 0.15 ENS), the groups whose response
// it measures, and whether it is also rendered the other way (brows lowered, a mouth narrowed,
// corners down; lips cannot part less than shut). Sizes of a clear, plausible expression at
// full amplitude (the clips' 80th-95th percentile in FAPU): brows up by 0.15 ENS, a mouth 20%
// wider, the lips parted by about an MNS with the jaw half an MNS down, the upper lids raised by
// 0.3 IRISD.
struct Probe {
    std::initializer_list<std::pair<int, double>> faps;
    std::initializer_list<ResponseGroup> groups;
    bool bothWays;
};
const Probe kProbes[] = {
    {{{31, 0.15}, {32, 0.15}, {33, 0.15}, {34, 0.15}, {35, 0.15}, {36, 0.15}},
     {ResponseGroup::Brows},
     true},
    {{{53, 0.1}, {54, 0.1}}, {ResponseGroup::MouthWidth}, true},
    {{{59, 0.2}, {60, 0.2}}, {ResponseGroup::MouthCorners}, true},
    {{{3, 0.5}, {4, 0.05}, {5, -0.5}, {52, -0.5}, {57, -0.45}, {58, -0.45}},
     {ResponseGroup::LipsApart, ResponseGroup::Jaw},
     false},
    {{{19, -0.3}, {20, -0.3}}, {ResponseGroup::LidsRaised}, false},
};
constexpr double kScales[] = {0.4, 0.7, 1.0};

// A group's feature change between two faces' features, in eye distances: the same whether the
// features are read off a render by the fit (measureFeatures) or off the FPs the FAPs moved
// (featuresOfFps, the meter's definitions on the FPs that are those landmarks).
double change(ResponseGroup g, const face::FeatureVector &rest, const face::FeatureVector &now) {
    auto d = [&](face::Feature f) {
        return now[static_cast<std::size_t>(f)] - rest[static_cast<std::size_t>(f)];
    };
    switch (g) {
        case ResponseGroup::Brows:
            return 0.5 * (d(face::Feature::BrowInner) + d(face::Feature::BrowOuter));
        case ResponseGroup::MouthWidth:
            return d(face::Feature::MouthWidth);
        case ResponseGroup::MouthCorners:
            return d(face::Feature::MouthCorners);
        case ResponseGroup::LipsApart:
            return d(face::Feature::MouthOpen);
        case ResponseGroup::Jaw:
            return d(face::Feature::JawDrop);
        case ResponseGroup::LidsRaised:
            return d(face::Feature::EyeBoth);
    }
    return 0;
}

}  // namespace

const char *responseGroupName(ResponseGroup g) {
    return kNames[static_cast<std::size_t>(g)];
}

double mouthOpenShare(const mpeg4::FapVector &faps) {
    // lower_t_midlip (4) is positive down, raise_b_midlip (5) positive up: both close the mouth.
    const double open = -(faps[slot(4)] + faps[slot(5)]) / 1024.0;
    return std::clamp((open - kGainFadeFrom) / (kGainFadeTo - kGainFadeFrom), 0.0, 1.0);
}

namespace {
// mouthCarried with the open share already known.
double carriedAt(const mpeg4::FapVector &faps, double openShare) {
    // lower_t_midlip_o (51) is positive down, raise_b_midlip_o (52) positive up; the corners'
    // raise_*_cornerlip_o (59, 60) positive up, all in MNS.
    return (1 - openShare) * 0.5 * (faps[slot(52)] - faps[slot(51)]);
}
}  // namespace

double mouthCarried(const mpeg4::FapVector &faps) { return carriedAt(faps, mouthOpenShare(faps)); }

mpeg4::FapVector ResponseGains::apply(const mpeg4::FapVector &faps) const {
    mpeg4::FapVector out = faps;
    const double faded = mouthOpenShare(faps);
    const double carried = carriedAt(faps, faded);
    for (const GroupFaps &g : kGroups) {
        const double k = of(g.group);
        if (k == 1) continue;
        const bool mouth = g.group == ResponseGroup::MouthWidth || g.group == ResponseGroup::MouthCorners;
        for (const int fap : g.faps) {
            const std::size_t i = slot(fap);
            if (g.negativeOnly && !(out[i] < 0)) continue;
            // The corners' gain is for their movement against the lips' middles (mouthCarried);
            // the mouth narrowed or its corners down (negative) on an open mouth: faded.
            const double c = g.group == ResponseGroup::MouthCorners ? carried : 0.0;
            const double own = out[i] - c;
            const bool fades = mouth && own < 0;
            out[i] = c + own * (fades ? 1 + (1 - faded) * (k - 1) : k);
        }
    }
    return out;
}

bool ResponseGains::identity() const {
    return std::all_of(gain.begin(), gain.end(), [](double k) { return k == 1; });
}

std::string ResponseGains::describe() const {
    std::string s;
    char buf[96];
    for (std::size_t g = 0; g < kResponseGroupCount; ++g) {
        std::snprintf(buf, sizeof buf, "%s%s x%.2f (read %.2f +- %.2f)", g ? ", " : "", kNames[g],
                      gain[g], read[g], error[g]);
        s += buf;
    }
    return s;
}

Result<ResponseGains> measureResponse(std::shared_ptr<const texture::FtdModel> model,
                                      const TargetFace &target, const SynthOptions &options,
                                      face::FaceLandmarker &landmarker,
                                      const ResponseOptions &bounds) {
    SynthOptions probeOptions = options;
    probeOptions.method = Method::Geometry;
    probeOptions.response = ResponseGains{};
    auto synth = Synthesizer::create(std::move(model), target, probeOptions);
    if (!synth) return synth.error();

    // One face box for every probe, found on the portrait at rest: the probes then differ in the
    // face alone, not in where the detector put its box.
    const cv::Rect grown = [&] {
        const cv::Rect b = target.faceBox.empty() ? target.region : target.faceBox;
        const int mx = b.width / 2, my = b.height / 2;
        return cv::Rect(b.x - mx, b.y - my, b.width + 2 * mx, b.height + 2 * my) &
               cv::Rect(cv::Point(0, 0), target.image.size());
    }();
    std::vector<face::FaceBox> faces;
    for (double s : {target.detectScale > 0 ? target.detectScale : 1.0, 1.0, 0.5, 2.0}) {
        faces = landmarker.detect(target.image(grown), {s});
        if (!faces.empty()) break;
    }
    if (faces.empty())
        return makeError(ErrorCode::NotFound,
                         "the response probes: no face found in the target at rest");
    cv::Rect2d box = faces.front().rect;
    box.x += grown.x;
    box.y += grown.y;
    const auto rest = face::measureFeatures(landmarker.fit(target.image, box));
    if (!rest)
        return makeError(ErrorCode::Degenerate,
                         "the response probes: the target's fit at rest is degenerate");

    const auto asked0 = face::featuresOfFps(target.fps);
    if (!asked0)
        return makeError(ErrorCode::Degenerate,
                         "the response probes: the target's FPs are degenerate");

    // Per group, (commanded, read) pairs over the probes.
    std::array<std::vector<std::pair<double, double>>, kResponseGroupCount> pairs;
    cv::Mat frame;
    for (const Probe &p : kProbes) {
        for (const double sign : {1.0, -1.0}) {
            if (sign < 0 && !p.bothWays) continue;
            for (const double scale : kScales) {
                mpeg4::FapVector faps{};
                for (const auto &[fap, value] : p.faps)
                    faps[slot(fap)] = sign * value * scale * 1024.0;
                if (auto r = synth->render(faps, frame); !r) return r.error();
                const auto now = face::measureFeatures(landmarker.fit(frame, box));
                const auto asked =
                    face::featuresOfFps(mpeg4::applyFaps(target.fps, target.fapus, faps));
                if (!now || !asked) continue;
                for (const ResponseGroup g : p.groups) {
                    pairs[static_cast<std::size_t>(g)].emplace_back(change(g, *asked0, *asked),
                                                                    change(g, *rest, *now));
                }
            }
        }
    }
    // The share read: the least-squares slope through zero. A fit that jumps about from one
    // probe to the next (a slope's standard error over a fifth to three tenths of it) is
    // followed less, then not at all.
    ResponseGains out;
    for (std::size_t g = 0; g < kResponseGroupCount; ++g) {
        double cc = 0, cr = 0;
        for (const auto &[c, r] : pairs[g]) cc += c * c, cr += c * r;
        if (pairs[g].size() < 3 || !(cc > 0)) continue;
        const double slope = cr / cc;
        double rss = 0;
        for (const auto &[c, r] : pairs[g]) rss += (r - slope * c) * (r - slope * c);
        out.read[g] = slope;
        out.error[g] = std::sqrt(rss / static_cast<double>(pairs[g].size() - 1) / cc);
        out.gain[g] = responseGain(slope, out.error[g], bounds);
    }
    return out;
}

double responseGain(double read, double error, const ResponseOptions &bounds) {
    if (!(read > 0) || !(bounds.readRamp > 0) || !(bounds.errorRamp > 0)) return 1;
    const double full = std::clamp(1.0 / read, bounds.minGain, bounds.maxGain);
    const double byRead = std::clamp((read - bounds.minRead) / bounds.readRamp, 0.0, 1.0);
    const double byError = std::clamp(
        (bounds.maxError + bounds.errorRamp - error / read) / bounds.errorRamp, 0.0, 1.0);
    return 1 + (full - 1) * byRead * byError;
}

}  // namespace ftd::synth
