#pragma once
// Small clips made on the fly for the driver tests: a temporary folder, image sequences and short
// videos whose frame k says which one it is: the top half has level 20 + 7 * (k % 32), the
// bottom half 20 + 7 * (k / 32) (flat 8x8 blocks, so JPEG keeps the levels).
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace ftd::test {

class TempDir {
  public:
    TempDir() {
        std::string tmpl = (std::filesystem::temp_directory_path() / "ftd-test-XXXXXX").string();
        if (::mkdtemp(tmpl.data()) != nullptr) path_ = tmpl;
    }
    ~TempDir() {
        std::error_code ec;
        if (!path_.empty()) std::filesystem::remove_all(path_, ec);
    }
    TempDir(const TempDir &) = delete;
    TempDir &operator=(const TempDir &) = delete;
    const std::string &path() const { return path_; }
    std::string operator/(const std::string &name) const { return path_ + "/" + name; }

  private:
    std::string path_;
};

// Requires size.height a multiple of 16 and k < 1024.
inline cv::Mat flatFrame(int k, cv::Size size = {64, 48}) {
    cv::Mat m(size, CV_8UC3, cv::Scalar::all(20 + 7 * (k / 32)));
    m.rowRange(0, size.height / 2).setTo(cv::Scalar::all(20 + 7 * (k % 32)));
    return m;
}

// Which frame a picture made by flatFrame() is (tolerates codec loss and resizing).
inline int frameIdOf(const cv::Mat &m) {
    const int h = m.rows;
    const double top = cv::mean(m.rowRange(0, h / 2 - h / 8))[0];
    const double bottom = cv::mean(m.rowRange(h / 2 + h / 8, h))[0];
    return static_cast<int>(std::lround((top - 20) / 7)) +
           32 * static_cast<int>(std::lround((bottom - 20) / 7));
}

// Writes f1.png ... fN.png (unpadded, so sorting must be numeric) into `dir`.
inline void writeImageFolder(const std::string &dir, int n, cv::Size size = {64, 48}) {
    std::filesystem::create_directories(dir);
    for (int k = 0; k < n; ++k)
        cv::imwrite(dir + "/f" + std::to_string(k + 1) + ".png", flatFrame(k, size));
}

// An MJPG .avi of n frames (every frame a key frame, so decoding is exact and fast).
inline bool writeVideo(const std::string &path, int n, double fps, cv::Size size = {64, 48}) {
    cv::VideoWriter w(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, size);
    if (!w.isOpened()) return false;
    for (int k = 0; k < n; ++k) w.write(flatFrame(k, size));
    return true;
}

}  // namespace ftd::test
