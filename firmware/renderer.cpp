#include "firmware/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/ftd/model.hpp"
#include "core/synth/synthesizer.hpp"
#include "core/synth/target.hpp"
#include "drivers/files/file_io.hpp"
#include "drivers/files/image_file.hpp"
#include "firmware/log.hpp"

namespace ftd::firmware {
namespace {

class SynthRenderer final : public Renderer {
  public:
    explicit SynthRenderer(synth::Synthesizer synthesizer)
        : synth_(std::move(synthesizer)), size_(synth_.target().image.size()) {}

    Result<void> render(const mpeg4::FapVector &faps, const synth::HeadPose &head, const synth::PerformerFrame *performer,
                        cv::Mat &frame) override {
        // The synthesizer rewrites only the target's region of an earlier frame of its own.
        if (frame.size() != size_ || frame.type() != CV_8UC3) frame.release();
        return synth_.render(faps, frame, performer, head);
    }
    cv::Size size() const override { return size_; }
    cv::Rect touched() const override { return synth_.touched(); }

  private:
    synth::Synthesizer synth_;
    cv::Size size_;
};

Result<std::unique_ptr<Renderer>> build(const AvatarSettings &settings, face::FaceLandmarker &landmarker) {
    if (auto ready = drivers::waitForInput(settings.model); !ready)
        return makeError(ready.error().code, "avatar.model: " + ready.error().message);
    std::ifstream in(settings.model, std::ios::binary);
    if (!in) return makeError(ErrorCode::NotFound, "avatar.model: cannot read " + settings.model);
    auto model = texture::readModel(in, settings.model, std::uint64_t(settings.maxModelMb) << 20);
    if (!model) {
        Error e = model.error();
        e.message = "avatar.model: " + e.message;
        if (e.code == ErrorCode::InvalidArgument) e.message += " (avatar.max_model_mb raises it)";
        return e;
    }

    drivers::ImageLimits limits;
    limits.maxPixels = std::int64_t{settings.maxTargetMegapixels} * 1'000'000;
    limits.raisedBy = "avatar.max_target_megapixels";
    auto read = drivers::readImageFile(settings.target, limits);
    if (!read) return makeError(read.error().code, "avatar.target: " + read.error().message);
    cv::Mat image = std::move(*read);
    // Smaller than this holds no face the detector can find (it needs about 80 px), and a
    // sliver (20000x1) would scale to nothing below.
    constexpr int kMinSide = 32;
    if (image.cols < kMinSide || image.rows < kMinSide) {
        return makeError(ErrorCode::InvalidArgument,
                         "avatar.target: " + settings.target + ": " + std::to_string(image.cols) + "x" +
                             std::to_string(image.rows) + " pixels is too small for a portrait (at least " +
                             std::to_string(kMinSide) + "x" + std::to_string(kMinSide) + ")");
    }
    // At most max_width wide, even sides (the video sink and most MJPEG viewers prefer them).
    auto fitted = [&](int width) {
        cv::Mat out = image;
        if (image.cols > width) {
            const double s = static_cast<double>(width) / image.cols;
            const cv::Size to(width, std::max(2, static_cast<int>(std::lround(image.rows * s))));
            cv::resize(image, out, to, 0, 0, cv::INTER_AREA);
        }
        return out(cv::Rect(0, 0, out.cols & ~1, out.rows & ~1)).clone();
    };
    auto target = synth::enrolTarget(fitted(settings.maxWidth), landmarker);
    if (target && target->enlarged > 1 && image.cols > settings.maxWidth) {
        // A face too small at max_width (a wide picture, a face far off): scaled down less, from
        // the picture's own pixels, rather than down and up again; enlarged only beyond them.
        const int width = std::min(image.cols, static_cast<int>(std::ceil(settings.maxWidth * target->enlarged)));
        if (auto wider = synth::enrolTarget(fitted(width), landmarker); wider) {
            log::warn("avatar.target: " + settings.target + ": its face is small at avatar.max_width " +
                      std::to_string(settings.maxWidth) + ": the avatar is " + std::to_string(wider->image.cols) +
                      " px wide instead (each frame costs more)");
            target = std::move(wider);
        }
    }
    if (!target) {
        return makeError(target.error().code,
                         "avatar.target: " + settings.target + ": " + target.error().message);
    }
    if (!target->otherFaces.empty()) log::warn("avatar.target: " + settings.target + ": " + target->otherFaces);
    if (target->enlarged > 1) log::warn("avatar.target: " + settings.target + ": " + synth::describeEnlarged(*target));
    if (!target->runsOff.empty()) log::warn("avatar.target: " + settings.target + ": " + target->runsOff);
    auto method = synth::parseMethod(settings.method);
    if (!method) return makeError(ErrorCode::InvalidArgument, "avatar.method: " + method.error().message);
    synth::SynthOptions options;
    options.method = *method;
    options.maxRollDegrees = settings.headRollDegrees;
    options.maxYawDegrees = settings.headYawDegrees;
    options.maxPitchDegrees = settings.headPitchDegrees;
    options.mouthByEyeSeparation = settings.mouthUnits != "mns";
    options.lidsByEyeSeparation = settings.lidUnits != "irisd";
    options.browsByEyeSeparation = settings.browUnits != "ens";
    auto shared = std::make_shared<const texture::FtdModel>(std::move(*model));
    if (settings.response) {
        // A portrait whose response cannot be measured is still driven, by the FAPs as given.
        if (auto gains = synth::measureResponse(shared, *target, options, landmarker); gains) {
            options.response = *gains;
            log::info("avatar.target: " + settings.target + ": response " + gains->describe());
        } else {
            log::warn("avatar.target: " + settings.target + ": " + gains.error().message + "; driven without response gains");
        }
    }
    auto synthesizer = synth::Synthesizer::create(shared, std::move(*target), options);
    if (!synthesizer) return synthesizer.error();
    return std::unique_ptr<Renderer>(new SynthRenderer(std::move(*synthesizer)));
}

}  // namespace

Result<std::unique_ptr<Renderer>> makeRenderer(const AvatarSettings &settings,
                                               face::FaceLandmarker &landmarker) {
    // A reload runs this beside a running pipeline: whatever OpenCV or dlib throw on a picture
    // nobody tried is a failed reload, not a dead daemon.
    try {
        return build(settings, landmarker);
    } catch (const std::exception &e) {
        return makeError(ErrorCode::Internal, "avatar: " + settings.target + ": " + e.what());
    }
}

}  // namespace ftd::firmware
