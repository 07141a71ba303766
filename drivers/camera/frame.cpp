#include "drivers/camera/frame.hpp"

#include <utility>

namespace ftd::drivers {

namespace {

class MatBuffer final : public FrameBuffer {
  public:
    explicit MatBuffer(cv::Mat m) : mat_(std::move(m)) {}
    const std::uint8_t *data() const noexcept override { return mat_.data; }
    std::size_t capacity() const noexcept override { return mat_.step[0] * mat_.rows; }
    cv::Mat sharedMat() const override { return mat_; }

  private:
    cv::Mat mat_;
};

class BytesBuffer final : public FrameBuffer {
  public:
    explicit BytesBuffer(std::vector<std::uint8_t> b) : bytes_(std::move(b)) {}
    const std::uint8_t *data() const noexcept override { return bytes_.data(); }
    std::size_t capacity() const noexcept override { return bytes_.size(); }

  private:
    std::vector<std::uint8_t> bytes_;
};

}  // namespace

Frame::Frame(FrameInfo info, std::unique_ptr<FrameBuffer> buffer) noexcept
    : info_(info), buffer_(std::move(buffer)) {}

Frame::~Frame() {
    release();
}

Frame::Frame(Frame &&other) noexcept
    : info_(other.info_),
      buffer_(std::move(other.buffer_)),
      bgr_(std::move(other.bgr_)),
      grey_(std::move(other.grey_)) {}

Frame &Frame::operator=(Frame &&other) noexcept {
    if (this != &other) {
        release();
        info_ = other.info_;
        buffer_ = std::move(other.buffer_);
        bgr_ = std::move(other.bgr_);
        grey_ = std::move(other.grey_);
    }
    return *this;
}

Frame Frame::fromMat(const cv::Mat &image, std::uint64_t sequence,
                     std::chrono::nanoseconds timestamp) {
    if (image.empty() || image.dims != 2 || (image.type() != CV_8UC3 && image.type() != CV_8UC1))
        return {};
    FrameInfo info;
    info.sequence = sequence;
    info.timestamp = timestamp;
    info.pixelFormat = image.type() == CV_8UC3 ? PixelFormat::Bgr24 : PixelFormat::Grey;
    info.width = image.cols;
    info.height = image.rows;
    info.stride = image.step[0];
    info.bytesUsed = image.step[0] * static_cast<std::size_t>(image.rows - 1) +
                     image.elemSize() * static_cast<std::size_t>(image.cols);
    return Frame(info, std::make_unique<MatBuffer>(image));
}

Frame Frame::fromBytes(FrameInfo info, std::vector<std::uint8_t> bytes) {
    info.bytesUsed = bytes.size();
    return Frame(info, std::make_unique<BytesBuffer>(std::move(bytes)));
}

const std::uint8_t *Frame::data() const noexcept {
    return buffer_ ? buffer_->data() : nullptr;
}

ImageView Frame::view() const noexcept {
    ImageView v;
    v.format = info_.pixelFormat;
    v.width = info_.width;
    v.height = info_.height;
    v.stride = info_.stride;
    v.data = data();
    v.bytes = buffer_ ? info_.bytesUsed : 0;
    v.uv = buffer_ ? buffer_->uvPlane() : nullptr;
    return v;
}

Result<cv::Mat> Frame::bgr() const {
    if (!bgr_.empty()) return bgr_;
    if (!buffer_)
        return makeError(ErrorCode::InvalidArgument, "bgr() of an empty or released frame");
    if (info_.pixelFormat == PixelFormat::Bgr24) {
        cv::Mat shared = buffer_->sharedMat();
        if (!shared.empty() && shared.cols == info_.width && shared.rows == info_.height) {
            bgr_ = shared;
            return bgr_;
        }
    }
    if (auto ok = convertToBgr(view(), bgr_); !ok) return ok.error();
    return bgr_;
}

Result<cv::Mat> Frame::grey() const {
    if (!grey_.empty()) return grey_;
    if (!buffer_) {
        // A released frame can still give grey from its cached BGR picture.
        if (bgr_.empty())
            return makeError(ErrorCode::InvalidArgument, "grey() of an empty or released frame");
        ImageView v{PixelFormat::Bgr24,
                    bgr_.cols,
                    bgr_.rows,
                    bgr_.step[0],
                    bgr_.data,
                    bgr_.step[0] * static_cast<std::size_t>(bgr_.rows),
                    nullptr};
        if (auto ok = convertToGrey(v, grey_); !ok) return ok.error();
        return grey_;
    }
    if (info_.pixelFormat == PixelFormat::Grey) {
        cv::Mat shared = buffer_->sharedMat();
        if (!shared.empty() && shared.cols == info_.width && shared.rows == info_.height) {
            grey_ = shared;
            return grey_;
        }
    }
    if (auto ok = convertToGrey(view(), grey_); !ok) return ok.error();
    return grey_;
}

Frame Frame::clone() const {
    if (!buffer_) return {};
    const std::uint8_t *p = buffer_->data();
    std::vector<std::uint8_t> bytes(p, p + info_.bytesUsed);
    FrameInfo info = info_;
    if (info_.pixelFormat == PixelFormat::Nv12 && buffer_->uvPlane() != nullptr) {
        // Make the copy contiguous: Y plane, then the UV plane right after it.
        const std::size_t yBytes = info_.stride * static_cast<std::size_t>(info_.height);
        const std::size_t uvBytes = info_.stride * static_cast<std::size_t>(info_.height / 2);
        bytes.assign(p, p + std::min(yBytes, info_.bytesUsed));
        bytes.resize(yBytes);
        const std::uint8_t *uv = buffer_->uvPlane();
        bytes.insert(bytes.end(), uv, uv + uvBytes);
    }
    Frame copy = fromBytes(info, std::move(bytes));
    copy.bgr_ = bgr_;  // immutable once made, so sharing the cache is safe
    copy.grey_ = grey_;
    return copy;
}

void Frame::release() noexcept {
    buffer_.reset();
}

}  // namespace ftd::drivers
