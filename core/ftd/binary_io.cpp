#include "core/ftd/binary_io.hpp"

namespace ftd::texture {

void BinaryWriter::mat(const Eigen::MatrixXd &m) {
    u64(static_cast<std::uint64_t>(m.rows()));
    u64(static_cast<std::uint64_t>(m.cols()));
    bytes(m.data(), sizeof(double) * static_cast<std::size_t>(m.size()));
}

void BinaryWriter::matf(const Eigen::MatrixXf &m) {
    u64(static_cast<std::uint64_t>(m.rows()));
    u64(static_cast<std::uint64_t>(m.cols()));
    bytes(m.data(), sizeof(float) * static_cast<std::size_t>(m.size()));
}

void BinaryWriter::image(const cv::Mat &m) {
    const cv::Mat c = m.isContinuous() ? m : m.clone();
    u32(static_cast<std::uint32_t>(c.rows));
    u32(static_cast<std::uint32_t>(c.cols));
    u32(static_cast<std::uint32_t>(c.type()));
    bytes(c.data, c.total() * c.elemSize());
}

void BinaryReader::fail(const std::string &why) {
    if (error_.empty()) error_ = why + " (at byte " + std::to_string(pos_) + ")";
}

bool BinaryReader::bytes(void *p, std::size_t n) {
    if (!ok()) return false;
    if (n > remaining()) {
        fail("truncated: " + std::to_string(n) + " bytes needed, " + std::to_string(remaining()) +
             " left");
        return false;
    }
    if (n == 0) return true;  // p may be null then (an empty Eigen matrix); memcpy forbids it
    std::memcpy(p, in_.data() + pos_, n);
    pos_ += n;
    return true;
}

std::uint32_t BinaryReader::u32() {
    std::uint32_t v = 0;
    return bytes(&v, 4) ? v : 0;
}
std::uint64_t BinaryReader::u64() {
    std::uint64_t v = 0;
    return bytes(&v, 8) ? v : 0;
}
double BinaryReader::f64() {
    double v = 0;
    return bytes(&v, 8) ? v : 0;
}

bool BinaryReader::count(std::uint64_t n, std::size_t elem, const char *what) {
    if (!ok()) return false;
    if (n > remaining() / elem) {
        fail(std::string("size field of ") + what + " (" + std::to_string(n) +
             ") exceeds the file");
        return false;
    }
    return true;
}

std::string BinaryReader::str(std::size_t maxLength) {
    const std::uint64_t n = u64();
    if (n > maxLength) {
        fail("string length " + std::to_string(n) + " is absurd");
        return {};
    }
    if (!count(n, 1, "string")) return {};
    std::string s(static_cast<std::size_t>(n), '\0');
    bytes(s.data(), s.size());
    return s;
}

Eigen::VectorXd BinaryReader::vec() {
    const std::uint64_t n = u64();
    if (!count(n, sizeof(double), "vector")) return {};
    Eigen::VectorXd v(static_cast<Eigen::Index>(n));
    bytes(v.data(), sizeof(double) * n);
    return v;
}

Eigen::VectorXf BinaryReader::vecf() {
    const std::uint64_t n = u64();
    if (!count(n, sizeof(float), "vector")) return {};
    Eigen::VectorXf v(static_cast<Eigen::Index>(n));
    bytes(v.data(), sizeof(float) * n);
    return v;
}

Eigen::MatrixXd BinaryReader::mat() {
    const std::uint64_t r = u64(), c = u64();
    if (c != 0 && r > (std::uint64_t{1} << 32)) fail("matrix rows absurd");
    if (c > (std::uint64_t{1} << 32)) fail("matrix columns absurd");
    if (!count(r * c, sizeof(double), "matrix")) return {};
    Eigen::MatrixXd m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
    bytes(m.data(), sizeof(double) * r * c);
    return m;
}

Eigen::MatrixXf BinaryReader::matf() {
    const std::uint64_t r = u64(), c = u64();
    if (c != 0 && r > (std::uint64_t{1} << 32)) fail("matrix rows absurd");
    if (c > (std::uint64_t{1} << 32)) fail("matrix columns absurd");
    if (!count(r * c, sizeof(float), "matrix")) return {};
    Eigen::MatrixXf m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
    bytes(m.data(), sizeof(float) * r * c);
    return m;
}

cv::Mat BinaryReader::image() {
    const std::uint32_t rows = u32(), cols = u32(), type = u32();
    if (!ok()) return {};
    const int depth = CV_MAT_DEPTH(static_cast<int>(type));
    const int ch = CV_MAT_CN(static_cast<int>(type));
    if (type > static_cast<std::uint32_t>(CV_MAKETYPE(CV_64F, 4)) || depth > CV_64F || ch > 4 ||
        rows > 16384 || cols > 16384) {
        fail("image header absurd");
        return {};
    }
    const std::size_t elem = CV_ELEM_SIZE(static_cast<int>(type));
    if (!count(std::uint64_t{rows} * cols, elem, "image")) return {};
    cv::Mat m(static_cast<int>(rows), static_cast<int>(cols), static_cast<int>(type));
    bytes(m.data, m.total() * m.elemSize());
    return m;
}

}  // namespace ftd::texture
