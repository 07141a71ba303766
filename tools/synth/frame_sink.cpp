#include "tools/synth/frame_sink.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>

namespace ftd::tools {

namespace {

// The path's extension from its last dot, lower-case ("" when there is none).
std::string extension(const std::string &path) {
    const auto slash = path.find_last_of('/');
    const auto dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    std::string e = path.substr(dot);
    std::transform(e.begin(), e.end(), e.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return e;
}

bool isVideo(const std::string &ext) {
    return ext == ".mp4" || ext == ".avi" || ext == ".mkv" || ext == ".mov";
}

bool isDirectory(const std::string &path) {
    struct stat st {};
    return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

}  // namespace

bool FrameSink::accepts(const std::string &path) {
    const std::string ext = extension(path);
    return ext.empty() || isVideo(ext) || isDirectory(path);
}

Result<FrameSink> FrameSink::open(const std::string &path, double fps, cv::Size size) {
    FrameSink s;
    s.path_ = path;
    const std::string ext = extension(path);
    if (isVideo(ext)) {
        const int fourcc = ext == ".avi" ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G')
                                         : cv::VideoWriter::fourcc('m', 'p', '4', 'v');
        s.video_ = std::make_unique<cv::VideoWriter>(path, cv::CAP_FFMPEG, fourcc, fps, size);
        if (!s.video_->isOpened()) {
            return makeError(ErrorCode::IoError, path + ": cannot open for writing as a video");
        }
        return s;
    }
    if (!accepts(path)) {
        return makeError(
            ErrorCode::InvalidArgument,
            path + ": --out must be a video (.mp4, .avi, .mkv, .mov) or a folder for PNGs");
    }
    if (::mkdir(path.c_str(), 0755) != 0 && errno != EEXIST) {
        return makeError(ErrorCode::IoError, path + ": cannot create the output folder", errno);
    }
    if (!isDirectory(path))
        return makeError(ErrorCode::IoError, path + ": exists and is not a folder");
    return s;
}

Result<void> FrameSink::write(const cv::Mat &frame) {
    if (video_) {
        video_->write(frame);
    } else {
        char name[32];
        std::snprintf(name, sizeof name, "/frame_%06d.png", count_);
        if (!cv::imwrite(path_ + name, frame))
            return makeError(ErrorCode::IoError, path_ + name + ": cannot write");
    }
    ++count_;
    return {};
}

}  // namespace ftd::tools
