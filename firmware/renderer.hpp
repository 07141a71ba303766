#pragma once
// Renderer: FAPs in, the avatar frame out — the seam between the pipeline and the synthesis
// (core/synth). makeRenderer() builds the real one (FTD synthesis of the stored target) from a
// validated config; the pipeline only sees this interface, so a reload swaps the whole renderer
// (model and target) between two frames.
// Ownership: a renderer owns its model reference, its target and its scratch.
// Thread-safety: not thread-safe; the daemon's render thread owns the renderer in use.

#include <memory>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "core/face/face_landmarker.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/synth/head_turn.hpp"
#include "firmware/config.hpp"

namespace ftd::synth {
struct PerformerFrame;  // core/synth/synthesizer.hpp
}

namespace ftd::firmware {

class Renderer {
  public:
    virtual ~Renderer() = default;
    // The target showing `faps` (all zero: the target at rest) with its head turned by `head`
    // (roll, yaw, pitch; all 0: facing front, upright) into `frame`, which is empty or an earlier
    // frame of this renderer (it is reused). Fails without throwing.
    // `performer` (may be null) is the camera frame the FAPs come from with its FPs: an opened
    // mouth shows the visitor's own mouth interior from it.
    virtual Result<void> render(const mpeg4::FapVector &faps, const synth::HeadPose &head, const synth::PerformerFrame *performer,
                                cv::Mat &frame) = 0;
    virtual cv::Size size() const = 0;  // every frame's size
    // The part of the frame the renders so far may have written: outside it every frame this
    // renderer gave holds what its first frame held there. The avatar's JPEG compares only this
    // part with the previous picture of the same renderer. By default the whole frame.
    virtual cv::Rect touched() const { return cv::Rect(cv::Point(0, 0), size()); }
};

// Reads the model (avatar.model) and the target (avatar.target), enrols the target with
// `landmarker` (borrowed for the call only), measures its response gains with it when
// avatar.response is on (synth::measureResponse, about 50 ms for a 640-px portrait here; a
// failed measurement is logged and the portrait driven without gains) and makes the
// synthesizer. Setup: errors name the file and the reason.
Result<std::unique_ptr<Renderer>> makeRenderer(const AvatarSettings &settings,
                                               face::FaceLandmarker &landmarker);

}  // namespace ftd::firmware
