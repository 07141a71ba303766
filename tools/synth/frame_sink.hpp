#pragma once
// Where ftd-synth's frames go: a video file (.mp4, .avi, .mkv, .mov, through cv::VideoWriter) or
// a folder of PNGs (frame_000000.png, frame_000001.png, ...). Owns its writer; not thread-safe.

#include <memory>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "core/common/result.hpp"

namespace ftd::tools {

class FrameSink {
  public:
    // Whether open() can make `path`: a video by its extension (any case), a name without an
    // extension (a folder, created if need be) or an existing folder. Only stats the path.
    static bool accepts(const std::string &path);

    // Opens a video of `fps` and `size`, or creates the folder. An error names the path.
    static Result<FrameSink> open(const std::string &path, double fps, cv::Size size);

    Result<void> write(const cv::Mat &frame);  // 8-bit BGR of the size given to open()
    int count() const { return count_; }       // frames written

  private:
    std::string path_;
    std::unique_ptr<cv::VideoWriter> video_;
    int count_ = 0;
};

}  // namespace ftd::tools
