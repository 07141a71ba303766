// Writes the binary seeds of the fuzz corpora (tests/fuzz/corpus/): two tiny models made here
// (no training data: a 16x16 crop, a 2-component PCA, a ridge and an RBF regressor), their
// payloads, and a small frame of every pixel format, the MJPEG ones encoded by OpenCV.
//   fuzz_make_seeds CORPUS_DIR      (e.g. tests/fuzz/corpus; the files are committed)
// Deterministic: the same build writes the same bytes, so regenerating shows no diff.

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "core/ftd/model.hpp"
#include "drivers/camera/pixel_format.hpp"

namespace {

using namespace ftd;

void write(const std::string &path, const std::string &bytes) {
    std::ofstream out(path, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) {
        std::fprintf(stderr, "make_seeds: cannot write %s\n", path.c_str());
        std::exit(1);
    }
    std::printf("%s (%zu bytes)\n", path.c_str(), bytes.size());
}

texture::FtdModel tinyModel(texture::RegressorKind kind, bool colour) {
    texture::FtdModel m;
    m.layout.size = cv::Size(16, 16);
    for (std::size_t i = 0; i < texture::kControlCount; ++i) {
        m.neutralControl.push_back({2.0 + static_cast<double>(i % 6) * 2.4,
                                    2.0 + static_cast<double>(i / 6) * 1.5});
    }
    m.triangles = {{0, 1, 6}, {1, 7, 6}, {1, 2, 7}};
    m.mask = cv::Mat(16, 16, CV_32FC1, cv::Scalar(1.0f));
    m.mask.row(0).setTo(0.0f);
    m.neutralCrop = cv::Mat(16, 16, CV_8UC3);
    cv::theRNG().state = 7;
    cv::randu(m.neutralCrop, cv::Scalar::all(40), cv::Scalar::all(220));
    m.eri.colour = colour;
    m.eri.scale = 0.25;
    m.finalise();
    const int dims = m.eriLayout().dims(), k = 2;
    m.pca.mean = Eigen::VectorXf::Ones(dims);
    m.pca.basis = Eigen::MatrixXf::Zero(dims, k);
    m.pca.basis(0, 0) = 1.0f;
    m.pca.basis(1, 1) = 1.0f;
    m.pca.eigenvalues = Eigen::Vector2d(0.3, 0.1);
    m.pca.totalVariance = 0.5;
    m.pca.cumulativeShare = {0.6, 0.8};
    const int n = 8, f = static_cast<int>(mpeg4::kProductFapCount);
    Eigen::MatrixXd x(n, f), y(n, k);
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < f; ++j) x(i, j) = ((i * 7 + j * 3) % 11) * 10.0 - 50.0;
        y(i, 0) = 0.01 * x(i, 0);
        y(i, 1) = -0.02 * x(i, 1);
    }
    auto reg = texture::FapRegressor::trainWith(x, y, kind, 1.0, 0.1, 0.5, 1.0);
    if (!reg) {
        std::fprintf(stderr, "make_seeds: %s\n", reg.error().message.c_str());
        std::exit(1);
    }
    m.regressor = std::move(*reg);
    m.metadataJson = R"({"tool":"fuzz_make_seeds"})";
    return m;
}

// The frame target's 8-byte header (fuzz_frame.cpp), then the pixels.
std::string frame(drivers::PixelFormat format, int flags, int width, int height, int stride,
                  const std::string &pixels) {
    int index = 0;
    for (int i = 0; i < 6; ++i) {
        if (drivers::kAllPixelFormats[i] == format) index = i;
    }
    std::string h = {static_cast<char>(index), static_cast<char>(flags),
                     static_cast<char>(width & 255), static_cast<char>(width >> 8),
                     static_cast<char>(height & 255), static_cast<char>(height >> 8),
                     static_cast<char>(stride & 255), static_cast<char>(stride >> 8)};
    return h + pixels;
}

std::string ramp(std::size_t n) {
    std::string s(n, '\0');
    for (std::size_t i = 0; i < n; ++i) s[i] = static_cast<char>((i * 37 + 11) & 255);
    return s;
}

}  // namespace

int main(int argc, char **argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: fuzz_make_seeds CORPUS_DIR\n");
        return 2;
    }
    const std::string dir = argv[1];
    using texture::RegressorKind;
    const auto ridge = texture::serialiseModel(tinyModel(RegressorKind::Ridge, false));
    const auto rbf = texture::serialiseModel(tinyModel(RegressorKind::NuRbf, true));
    for (const auto &[name, file] : {std::pair{"tiny_ridge_grey", ridge}, {"tiny_rbf_colour", rbf}}) {
        // The loader must accept what the writer wrote, or the seeds are no use.
        if (!texture::parseModel(file, name)) {
            std::fprintf(stderr, "make_seeds: %s does not load\n", name);
            return 1;
        }
        write(dir + "/model/" + name + ".ftd", file);
        write(dir + "/model_payload/" + name + ".bin", file.substr(24));
    }

    using drivers::PixelFormat;
    const int w = 8, h = 6;
    write(dir + "/frame/bgr24_8x6.bin", frame(PixelFormat::Bgr24, 0, w, h, 0, ramp(w * h * 3)));
    write(dir + "/frame/bgrx32_8x6_padded.bin",
          frame(PixelFormat::Bgrx32, 0, w, h, w * 4 + 8, ramp((w * 4 + 8) * h)));
    write(dir + "/frame/grey_8x6.bin", frame(PixelFormat::Grey, 0, w, h, 0, ramp(w * h)));
    write(dir + "/frame/yuyv_8x6.bin", frame(PixelFormat::Yuyv, 0, w, h, 0, ramp(w * h * 2)));
    write(dir + "/frame/nv12_8x6.bin", frame(PixelFormat::Nv12, 0, w, h, 0, ramp(w * h * 3 / 2)));
    write(dir + "/frame/nv12_8x6_uv_apart.bin",
          frame(PixelFormat::Nv12, 1, w, h, 0, ramp(w * h * 3 / 2)));
    cv::Mat img(h * 2, w * 2, CV_8UC3);
    cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(255));
    for (const auto &[name, params] :
         {std::pair{"mjpeg_16x12", std::vector<int>{cv::IMWRITE_JPEG_QUALITY, 50}},
          {"mjpeg_16x12_progressive",
           std::vector<int>{cv::IMWRITE_JPEG_QUALITY, 50, cv::IMWRITE_JPEG_PROGRESSIVE, 1}}}) {
        std::vector<std::uint8_t> jpeg;
        cv::imencode(".jpg", img, jpeg, params);
        write(dir + "/frame/" + name + ".bin",
              frame(PixelFormat::Mjpeg, 0, w * 2, h * 2, 0, std::string(jpeg.begin(), jpeg.end())));
    }
    cv::Mat grey;
    cv::extractChannel(img, grey, 1);
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", grey, jpeg, {cv::IMWRITE_JPEG_QUALITY, 50});
    write(dir + "/frame/mjpeg_16x12_grey.bin",
          frame(PixelFormat::Mjpeg, 0, w * 2, h * 2, 0, std::string(jpeg.begin(), jpeg.end())));
    return 0;
}
