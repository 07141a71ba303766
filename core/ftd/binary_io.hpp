#pragma once
// Little-endian binary serialisation for the model file: a writer that appends to a byte string
// and a bounds-checked reader over a byte view. The reader never trusts a size field: every
// count is checked against the bytes that remain before anything is allocated, and the first
// failure sticks (later reads return zeros) so that callers check once at the end.
// Not thread-safe (plain stateful helpers); use one per thread.

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

namespace ftd::texture {

class BinaryWriter {
public:
    explicit BinaryWriter(std::string &out) : out_(out) {}
    void bytes(const void *p, std::size_t n) { out_.append(static_cast<const char *>(p), n); }
    void u32(std::uint32_t v) { bytes(&v, 4); }  // the device and this host are little-endian
    void u64(std::uint64_t v) { bytes(&v, 8); }
    void f64(double v) { bytes(&v, 8); }
    void str(const std::string &s) { u64(s.size()); bytes(s.data(), s.size()); }
    void vec(const Eigen::VectorXd &v) { u64(static_cast<std::uint64_t>(v.size())); bytes(v.data(), sizeof(double) * static_cast<std::size_t>(v.size())); }
    void vecf(const Eigen::VectorXf &v) { u64(static_cast<std::uint64_t>(v.size())); bytes(v.data(), sizeof(float) * static_cast<std::size_t>(v.size())); }
    void mat(const Eigen::MatrixXd &m);
    void matf(const Eigen::MatrixXf &m);
    void image(const cv::Mat &m);  // any continuous-able cv::Mat: rows, cols, type, data

private:
    std::string &out_;
};

class BinaryReader {
public:
    explicit BinaryReader(std::string_view in) : in_(in) {}
    bool ok() const { return error_.empty(); }
    const std::string &error() const { return error_; }
    std::size_t remaining() const { return in_.size() - pos_; }
    void fail(const std::string &why);

    bool bytes(void *p, std::size_t n);
    std::uint32_t u32();
    std::uint64_t u64();
    double f64();
    std::string str(std::size_t maxLength = 1 << 20);
    Eigen::VectorXd vec();
    Eigen::VectorXf vecf();
    Eigen::MatrixXd mat();
    Eigen::MatrixXf matf();
    cv::Mat image();

private:
    // A count of `elem`-byte items that must fit in what remains.
    bool count(std::uint64_t n, std::size_t elem, const char *what);
    std::string_view in_;
    std::size_t pos_ = 0;
    std::string error_;
};

}  // namespace ftd::texture
