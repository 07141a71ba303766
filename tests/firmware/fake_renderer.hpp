#pragma once
// A Renderer test double for the pipeline tests: a flat picture whose grey level follows the
// first FAP (so a test can see what was shown), optionally slow (to make the queues drop).
#include <chrono>
#include <thread>

#include <opencv2/core.hpp>

#include "firmware/daemon.hpp"

namespace ftd::testing {

class FakeRenderer final : public firmware::Renderer {
  public:
    FakeRenderer(cv::Size size, std::chrono::milliseconds cost) : size_(size), cost_(cost) {}
    Result<void> render(const mpeg4::FapVector &faps, const synth::HeadPose &, const synth::PerformerFrame *, cv::Mat &frame) override {
        if (cost_.count() > 0) std::this_thread::sleep_for(cost_);
        frame.create(size_, CV_8UC3);
        frame.setTo(cv::Scalar::all(std::clamp(128.0 + faps[0] / 4.0, 0.0, 255.0)));
        return {};
    }
    cv::Size size() const override { return size_; }

  private:
    cv::Size size_;
    std::chrono::milliseconds cost_;
};

inline firmware::RendererFactory fakeRendererFactory(std::chrono::milliseconds cost = {}) {
    return [cost](const firmware::AvatarSettings &,
                  face::FaceLandmarker &) -> Result<std::unique_ptr<firmware::Renderer>> {
        return std::unique_ptr<firmware::Renderer>(new FakeRenderer({96, 128}, cost));
    };
}

}  // namespace ftd::testing
