#include "core/track/face_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <opencv2/imgproc.hpp>

#include "core/mpeg4/fap_limits.hpp"
#include "core/mpeg4/head_pose.hpp"
#include "core/track/face_appearance.hpp"

namespace ftd::track {

namespace {

double iou(const cv::Rect2d &a, const cv::Rect2d &b) {
    const double inter = (a & b).area();
    const double uni = a.area() + b.area() - inter;
    return uni > 0.0 ? inter / uni : 0.0;
}

cv::Point2d centre(const cv::Rect2d &r) { return {r.x + 0.5 * r.width, r.y + 0.5 * r.height}; }

std::string describeType(int type) {
    const int depth = CV_MAT_DEPTH(type), cn = CV_MAT_CN(type);
    static const char *depths[] = {"8U", "8S", "16U", "16S", "32S", "32F", "64F", "16F"};
    return std::string("CV_") + depths[depth & 7] + "C" + std::to_string(cn);
}

}  // namespace

const char *toString(TrackState s) {
    switch (s) {
        case TrackState::Searching: return "searching";
        case TrackState::Tracking: return "tracking";
        case TrackState::Uncertain: return "uncertain";
        case TrackState::Lost: return "lost";
    }
    return "?";
}

const char *toString(CalibrationPhase p) {
    switch (p) {
        case CalibrationPhase::None: return "none";
        case CalibrationPhase::Identifying: return "identifying";
        case CalibrationPhase::Collecting: return "collecting";
        case CalibrationPhase::Provisional: return "provisional";
        case CalibrationPhase::Final: return "final";
    }
    return "?";
}

FaceTracker::FaceTracker(face::FaceLandmarker &landmarker, const TrackerConfig &config)
    : landmarker_(landmarker),
      config_(config),
      calibrator_(config.calibration),
      fapFilter_(config.smoothing.faps),
      rollFilter_(config.smoothing.headRoll),
      pitchFilter_(config.smoothing.headRoll),
      yawFilter_(config.smoothing.headRoll) {
    config_.search.searchEvery = std::max(1, config_.search.searchEvery);
    config_.tracking.verifyEvery = std::max(1, config_.tracking.verifyEvery);
    config_.quality.lostAfter = std::max(1, config_.quality.lostAfter);
    config_.identity.probeFrames = std::max(1, config_.identity.probeFrames);
    config_.identity.sampleEvery = std::max(1, config_.identity.sampleEvery);
    config_.identity.referenceSamples = std::max(1, config_.identity.referenceSamples);
    config_.identity.nearestInYaw = std::max(1, config_.identity.nearestInYaw);
}

void FaceTracker::resetFilters() {
    fapFilter_.reset();
    rollFilter_.reset();
    pitchFilter_.reset();
    yawFilter_.reset();
}

void FaceTracker::reset() {
    held_ = false;
    poorRun_ = 0;
    sinceCheck_ = 0;
    lostAt_.reset();
    visitor_ = 0;
    phase_ = CalibrationPhase::None;
    calibrator_.reset();
    visitorSamples_.clear();
    visitorFrames_ = 0;
    probe_.clear();
    probeYaw_.clear();
    haveDriven_ = false;
    visitorHistogram_.release();
    appearanceRun_ = 0;
    resetFilters();
}

Result<TrackResult> FaceTracker::process(const cv::Mat &frame, double timestamp) {
    if (frame.empty()) return makeError(ErrorCode::InvalidArgument, "tracker: empty frame");
    const int type = frame.type();
    if (type != CV_8UC1 && type != CV_8UC3 && type != CV_8UC4) {
        return makeError(ErrorCode::InvalidArgument,
                         "tracker: frame type " + describeType(type) +
                             " (expected 8-bit grey, BGR or BGRA)");
    }
    if (!std::isfinite(timestamp)) {
        return makeError(ErrorCode::InvalidArgument, "tracker: timestamp is not finite");
    }
    cv::Mat grey;
    if (type == CV_8UC1) {
        grey = frame.isContinuous() ? frame : frame.clone();
        colour_ = nullptr;
    } else {
        // Converted where it is read (needGrey): a tracked face needs a fifth of the frame.
        grey_.create(frame.size(), CV_8UC1);
        grey = grey_;
        colour_ = &frame;
        greyValid_ = cv::Rect();
    }

    TrackResult out;
    out.timestamp = timestamp;
    if (held_) {
        track(grey, out);
    } else {
        search(grey, out);
    }
    if (out.state == TrackState::Lost) {
        held_ = false;
        lostAt_ = timestamp;
    }
    colour_ = nullptr;
    updateVisitor(frame, out);
    lastTimestamp_ = timestamp;
    ++frame_;
    return out;
}

void FaceTracker::needGrey(const cv::Rect &area) {
    if (!colour_) return;
    const cv::Rect r = area & cv::Rect(0, 0, grey_.cols, grey_.rows);
    if (r.empty() || (r & greyValid_) == r) return;
    // The bounding rectangle of both, converted afresh: a pixel's grey does not depend on its
    // neighbours, so converting a part gives exactly the whole frame's values there.
    const cv::Rect u = greyValid_.empty() ? r : (r | greyValid_);
    cv::Mat dst = grey_(u);
    cv::cvtColor((*colour_)(u), dst, colour_->type() == CV_8UC4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
    greyValid_ = u;
}

mpeg4::IbugLandmarks FaceTracker::fitAt(const cv::Mat &grey, const cv::Rect2d &box) {
    const face::FitOptions o{config_.tracking.fitBoxSide};
    needGrey(face::FaceLandmarker::fitRegion(box, o, grey.size()));
    return landmarker_.fit(grey, box, o);
}

std::vector<face::FaceBox> FaceTracker::detectFullFrame(const cv::Mat &grey) {
    needGrey(cv::Rect(0, 0, grey.cols, grey.rows));
    const double scale = std::min(1.0, config_.search.searchWidth / grey.cols);
    return landmarker_.detect(grey, {scale, 0.0});
}

void FaceTracker::search(const cv::Mat &grey, TrackResult &out) {
    out.state = TrackState::Searching;
    if (frame_ - lastSearch_ < config_.search.searchEvery) return;
    lastSearch_ = frame_;
    const std::vector<face::FaceBox> faces = detectFullFrame(grey);
    out.searched = true;
    out.facesSeen = static_cast<int>(faces.size());
    if (faces.empty()) return;
    const face::FaceBox *pick = &faces.front();  // largest first
    if (config_.search.pick == FacePick::MostCentral) {
        const cv::Point2d c(0.5 * grey.cols, 0.5 * grey.rows);
        double best = 1e300;
        for (const auto &f : faces) {
            const cv::Point2d d = centre(f.rect) - c;
            const double d2 = d.dot(d);
            if (d2 < best) {
                best = d2;
                pick = &f;
            }
        }
    }
    acquire(grey, pick->rect, out);
}

void FaceTracker::acquire(const cv::Mat &grey, const cv::Rect2d &box, TrackResult &out) {
    const mpeg4::IbugLandmarks lm = fitAt(grey, box);
    out.box = box;
    out.landmarks = lm;
    out.fps = mpeg4::fromIbug68(lm);
    out.quality.shapeResidual = shapeResidual(lm, landmarker_.meanShape());
    if (!(out.quality.shapeResidual <= config_.quality.maxShapeResidual)) {
        // The detector fired on something the predictor cannot shape as a face: keep looking.
        out.quality.poor = true;
        out.state = TrackState::Searching;
        return;
    }
    held_ = true;
    out.state = TrackState::Tracking;
    out.acquired = true;
    lastGood_ = lm;
    learnCorrection(box, lm, true);
    poorRun_ = 0;
    sinceCheck_ = 0;
}

void FaceTracker::learnCorrection(const cv::Rect2d &detection, const mpeg4::IbugLandmarks &lm,
                                  bool first) {
    const cv::Rect2d lb = face::FaceLandmarker::boxFromLandmarks(lm);
    if (!(lb.width > 0.0) || !(detection.width > 0.0)) return;
    const cv::Point2d d = centre(detection) - centre(lb);
    Correction c;
    c.dx = d.x / lb.width;
    c.dy = d.y / lb.width;
    c.logScale = std::log(detection.width / lb.width);
    const double w = first ? 1.0 : config_.tracking.boxLearning;
    correction_.dx += w * (c.dx - correction_.dx);
    correction_.dy += w * (c.dy - correction_.dy);
    correction_.logScale += w * (c.logScale - correction_.logScale);
}

cv::Rect2d FaceTracker::boxFor(const mpeg4::IbugLandmarks &lm) const {
    const cv::Rect2d lb = face::FaceLandmarker::boxFromLandmarks(lm);
    const cv::Point2d c = centre(lb) + cv::Point2d(correction_.dx, correction_.dy) * lb.width;
    const double side = lb.width * std::exp(correction_.logScale);
    return {c.x - 0.5 * side, c.y - 0.5 * side, side, side};
}

void FaceTracker::measure(const mpeg4::IbugLandmarks &lm, FrameQuality &q) const {
    q.shapeResidual = shapeResidual(lm, landmarker_.meanShape());
    q.nonRigidChange = nonRigidChange(lastGood_, lm);
    q.jump = rigidJump(lastGood_, lm).translation;
}

FaceTracker::Check FaceTracker::recheck(const cv::Mat &grey, const cv::Rect2d &box) {
    Check check;
    const auto &tc = config_.tracking;
    const double side = box.width;
    if (!(side > 1.0)) return check;
    const cv::Point2d c = centre(box);
    const double half = 0.5 * tc.verifyMargin * side;
    const cv::Rect roi = cv::Rect(cv::Point(static_cast<int>(std::floor(c.x - half)),
                                            static_cast<int>(std::floor(c.y - half))),
                                  cv::Point(static_cast<int>(std::ceil(c.x + half)),
                                            static_cast<int>(std::ceil(c.y + half)))) &
                         cv::Rect(0, 0, grey.cols, grey.rows);
    if (roi.width < 8 || roi.height < 8) return check;
    const double s = tc.verifyFaceSize / side;
    needGrey(roi);
    cv::resize(grey(roi), checkCrop_, cv::Size(), s, s, s < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
    const std::vector<face::FaceBox> found = landmarker_.detect(checkCrop_, {1.0, tc.verifyThreshold});
    for (const auto &f : found) {
        const cv::Rect2d r(roi.x + f.rect.x / s, roi.y + f.rect.y / s, f.rect.width / s,
                           f.rect.height / s);
        // A candidate belongs to the tracked face when it overlaps the box (another face in the
        // crop, or a weak candidate on the hair, does not).
        if (iou(r, box) < 0.3) continue;
        if (!check.found || f.score > check.score) {
            check.found = true;
            check.score = f.score;
            check.box = r;
        }
    }
    return check;
}

void FaceTracker::track(const cv::Mat &grey, TrackResult &out) {
    const auto &qc = config_.quality;
    const auto &tc = config_.tracking;
    cv::Rect2d box = boxFor(lastGood_);
    mpeg4::IbugLandmarks lm = fitAt(grey, box);
    FrameQuality &q = out.quality;
    measure(lm, q);

    const bool suspicious = !(q.shapeResidual <= qc.maxShapeResidual) ||
                            !(q.nonRigidChange <= qc.maxNonRigidChange) || !(q.jump <= qc.maxJump);
    ++sinceCheck_;
    if (suspicious || poorRun_ > 0 || sinceCheck_ >= tc.verifyEvery) {
        sinceCheck_ = 0;
        const Check check = recheck(grey, box);
        q.checked = true;
        q.detectorScore = check.found ? check.score : -std::numeric_limits<double>::infinity();
        if (check.found && check.score >= 0.0) {
            // A real detection: keep the tracked box where the detector puts this face.
            if (iou(check.box, box) < tc.reseedIoU) {
                box = check.box;
                lm = fitAt(grey, box);
                measure(lm, q);
                out.reseeded = true;
            }
            learnCorrection(check.box, lm, false);
        }
    }
    bool poor = !(q.shapeResidual <= qc.maxShapeResidual) ||
                (q.checked && !(q.detectorScore >= qc.minDetectorScore));
    if (poor) {
        // The fit degraded: look for the face over the whole frame, in case it moved away from
        // the box faster than the box could follow. Stay with this face: take the detection
        // nearest the tracked box, and only one that overlaps it.
        const std::vector<face::FaceBox> faces = detectFullFrame(grey);
        out.searched = true;
        out.facesSeen = static_cast<int>(faces.size());
        const face::FaceBox *best = nullptr;
        double bestOverlap = 0.0;
        const cv::Rect2d wide(box.x - 0.5 * box.width, box.y - 0.5 * box.height, 2 * box.width,
                              2 * box.height);
        for (const auto &f : faces) {
            const double o = (f.rect & wide).area() / f.rect.area();
            if (o > 0.5 && o > bestOverlap) {
                bestOverlap = o;
                best = &f;
            }
        }
        if (best) {
            box = best->rect;
            const mpeg4::IbugLandmarks relm = fitAt(grey, box);
            FrameQuality rq = q;
            measure(relm, rq);
            if (rq.shapeResidual <= qc.maxShapeResidual) {
                lm = relm;
                q.shapeResidual = rq.shapeResidual;
                q.nonRigidChange = rq.nonRigidChange;
                q.jump = rq.jump;
                q.detectorScore = std::max(q.checked ? q.detectorScore : best->score, best->score);
                q.checked = true;
                learnCorrection(box, lm, false);
                out.reseeded = true;
                poor = false;
            }
        }
    }
    out.box = box;
    out.landmarks = lm;
    out.fps = mpeg4::fromIbug68(lm);
    q.poor = poor;
    if (poor) {
        ++poorRun_;
        q.poorRun = poorRun_;
        out.state = poorRun_ >= qc.lostAfter ? TrackState::Lost : TrackState::Uncertain;
        return;  // the box stays on the last good frame: it must not follow a hand away
    }
    poorRun_ = 0;
    out.state = TrackState::Tracking;
    lastGood_ = lm;
}

double FaceTracker::identityDistanceToVisitor(const IdentitySignature &probe, double yaw) const {
    std::vector<std::pair<double, double>> byYaw;  // |yaw difference|, distance
    byYaw.reserve(visitorSamples_.size());
    for (const Sample &s : visitorSamples_) {
        byYaw.emplace_back(std::abs(s.yaw - yaw), identityDistance(probe, s.signature));
    }
    const std::size_t k = std::min<std::size_t>(byYaw.size(),
                                                static_cast<std::size_t>(config_.identity.nearestInYaw));
    std::partial_sort(byYaw.begin(), byYaw.begin() + static_cast<std::ptrdiff_t>(k), byYaw.end());
    double d = 0.0;
    for (std::size_t i = 0; i < k; ++i) d += byYaw[i].second;
    return k ? d / static_cast<double>(k) : std::numeric_limits<double>::infinity();
}

void FaceTracker::startVisitor(TrackResult &out) {
    ++visitor_;
    out.newVisitor = true;
    calibrator_.reset();
    visitorSamples_.clear();
    visitorFrames_ = 0;
    probe_.clear();
    probeYaw_.clear();
    haveDriven_ = false;
    visitorHistogram_.release();
    appearanceRun_ = 0;
    phase_ = CalibrationPhase::Collecting;
}

void FaceTracker::blendNeutral(double t) {
    const mpeg4::FeaturePoints &target = calibrator_.neutral();
    const mpeg4::Fapus &fapus = calibrator_.fapus();
    const double tau = config_.smoothing.neutralBlendSeconds;
    if (!haveDriven_ || !(tau > 0.0)) {
        drivenNeutral_ = target;
        drivenFapus_ = fapus;
        haveDriven_ = true;
        drivenAt_ = t;
        return;
    }
    const double w = 1.0 - std::exp(-std::max(0.0, t - drivenAt_) / tau);
    drivenAt_ = t;
    for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) {
        drivenNeutral_[i] += (target[i] - drivenNeutral_[i]) * w;
    }
    drivenFapus_.irisd += w * (fapus.irisd - drivenFapus_.irisd);
    drivenFapus_.es += w * (fapus.es - drivenFapus_.es);
    drivenFapus_.ens += w * (fapus.ens - drivenFapus_.ens);
    drivenFapus_.mns += w * (fapus.mns - drivenFapus_.mns);
    drivenFapus_.mw += w * (fapus.mw - drivenFapus_.mw);
}

bool FaceTracker::appearanceChanged(const cv::Mat &frame, TrackResult &out) {
    const auto &ic = config_.identity;
    if (!ic.appearance) return false;
    const cv::Mat h = faceHistogram(frame, out.landmarks);
    if (h.empty()) return false;
    if (visitorHistogram_.empty() || visitorHistogram_.type() != h.type() ||
        visitorHistogram_.size != h.size) {
        visitorHistogram_ = h;
        appearanceRun_ = 0;
        return false;
    }
    out.appearanceDistance = appearanceDistance(h, visitorHistogram_);
    if (out.appearanceDistance > ic.maxAppearanceDistance) {
        if (++appearanceRun_ >= ic.appearanceFrames) {
            visitorHistogram_ = h;
            appearanceRun_ = 0;
            return true;
        }
        return false;
    }
    appearanceRun_ = 0;
    cv::addWeighted(visitorHistogram_, 1.0 - ic.appearanceLearning, h, ic.appearanceLearning, 0.0,
                    visitorHistogram_);
    return false;
}

void FaceTracker::updateVisitor(const cv::Mat &frame, TrackResult &out) {
    if (out.acquired) {
        resetFilters();
        const bool forgotten = lostAt_ && out.timestamp - *lostAt_ >
                                              config_.identity.forgetAfterSeconds;
        if (visitor_ == 0 || forgotten || visitorSamples_.empty()) {
            startVisitor(out);
        } else {
            phase_ = CalibrationPhase::Identifying;
            probe_.clear();
            probeYaw_.clear();
        }
    }
    out.visitor = visitor_;
    if (out.state != TrackState::Tracking) {
        out.calibration = phase_;
        return;
    }

    if (appearanceChanged(frame, out) && !out.newVisitor) {
        // Someone else under the box: a visitor of their own from this frame on.
        resetFilters();
        const cv::Mat keep = visitorHistogram_;
        startVisitor(out);
        visitorHistogram_ = keep;
        out.visitor = visitor_;
    }
    const IdentitySignature sig = identitySignature(out.landmarks, landmarker_.meanShape());
    const double yaw = yawProxy(out.landmarks);
    if (phase_ == CalibrationPhase::Identifying) {
        probe_.push_back(sig);
        probeYaw_.push_back(yaw);
        if (static_cast<int>(probe_.size()) >= config_.identity.probeFrames) {
            const IdentitySignature m = medianSignature(probe_.data(), probe_.size());
            std::vector<double> ys = probeYaw_;
            std::nth_element(ys.begin(), ys.begin() + static_cast<std::ptrdiff_t>(ys.size() / 2), ys.end());
            out.identityDistance = identityDistanceToVisitor(m, ys[ys.size() / 2]);
            if (!(out.identityDistance <= config_.identity.maxDistance)) {
                startVisitor(out);
                out.visitor = visitor_;
            } else {
                phase_ = calibrator_.status() == NeutralCalibrator::Status::Final
                             ? CalibrationPhase::Final
                         : calibrator_.hasNeutral() ? CalibrationPhase::Provisional
                                                    : CalibrationPhase::Collecting;
            }
            probe_.clear();
            probeYaw_.clear();
        }
    }
    // The FPs the neutral and the FAPs are measured on: seen from the front with the 3D model.
    mpeg4::FeaturePoints fps = out.fps;
    std::optional<mpeg4::HeadPose3d> head;
    bool calibrationPose = true;
    if (config_.pose.model == PoseModel::MeanFace3d) {
        const double focal = mpeg4::focalLengthPx(frame.cols, config_.pose.horizontalFovDegrees);
        auto pose = mpeg4::fitHeadPose3d(out.landmarks);
        auto frontal = pose ? mpeg4::frontalFeaturePoints(
                                  out.fps, *pose, mpeg4::kMeanFace3d,
                                  config_.pose.turnSlide ? &mpeg4::kTurnSlide : nullptr, focal)
                            : Result<mpeg4::FeaturePoints>(pose.error());
        if (!frontal) {
            out.calibration = phase_;
            return;  // turned too far to measure expressions
        }
        head = *pose;
        fps = *frontal;
        constexpr double kDeg = 3.14159265358979323846 / 180.0;
        calibrationPose = std::abs(head->yaw) <= config_.pose.maxCalibrationYawDegrees * kDeg &&
                          std::abs(head->pitch) <= config_.pose.maxCalibrationPitchDegrees * kDeg;
    }
    if ((phase_ == CalibrationPhase::Collecting || phase_ == CalibrationPhase::Provisional) &&
        calibrationPose) {
        calibrator_.offer(fps);
        phase_ = calibrator_.status() == NeutralCalibrator::Status::Final ? CalibrationPhase::Final
                 : calibrator_.hasNeutral() ? CalibrationPhase::Provisional
                                            : CalibrationPhase::Collecting;
    }
    if (phase_ != CalibrationPhase::Identifying) {
        if (visitorFrames_ % config_.identity.sampleEvery == 0 &&
            static_cast<int>(visitorSamples_.size()) < config_.identity.referenceSamples) {
            visitorSamples_.push_back({sig, yaw});
        }
        ++visitorFrames_;
    }
    out.calibration = phase_;

    if (phase_ != CalibrationPhase::Provisional && phase_ != CalibrationPhase::Final) return;
    blendNeutral(out.timestamp);
    auto posed = mpeg4::removePose(fps, drivenNeutral_);
    if (!posed) return;
    out.rawFaps = mpeg4::extractFaps(posed->points, drivenNeutral_, drivenFapus_);
    out.fapus = drivenFapus_;
    out.clampedFaps = mpeg4::clampFaps(out.rawFaps);
    clampedTotal_ += out.clampedFaps;
    out.rawHeadRoll = posed->headRollFap;
    if (head) {
        // The frontal FPs carry no roll: the head's own angles, from the camera's view.
        out.rawHeadRoll = head->rollFap();
        out.rawHeadPitch = head->pitchFap();
        out.rawHeadYaw = head->yawFap();
        out.hasHeadPitchYaw = true;
    }
    out.hasFaps = true;
    if (config_.smoothing.enabled) {
        out.faps = fapFilter_.filter(out.rawFaps, out.timestamp);
        out.headRoll = rollFilter_.filter(out.rawHeadRoll, out.timestamp);
        if (head) {
            out.headPitch = pitchFilter_.filter(out.rawHeadPitch, out.timestamp);
            out.headYaw = yawFilter_.filter(out.rawHeadYaw, out.timestamp);
        }
    } else {
        out.faps = out.rawFaps;
        out.headRoll = out.rawHeadRoll;
        out.headPitch = out.rawHeadPitch;
        out.headYaw = out.rawHeadYaw;
    }
}

}  // namespace ftd::track
