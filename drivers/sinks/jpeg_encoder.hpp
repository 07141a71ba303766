#pragma once
// JpegEncoder: the baseline JPEGs of a stream of same-size BGR pictures (the avatar, where only
// the face changes from one frame to the next), re-encoding only the parts that changed.
//
// Every JPEG it makes has a restart marker after each tile (a run of 16x16 MCUs, several per MCU
// row). At a restart the encoder empties its bit buffer and resets the DC predictions, so a
// tile's entropy-coded bytes depend on that tile's pixels alone (with libjpeg's standard Huffman
// tables, 4:2:0, the integer DCT). encode() compares the picture with the previous one tile by
// tile, encodes only the rectangle of tiles that changed, and splices their bytes in among the
// cached ones: the result is byte for byte what encoding the whole picture gives
// (encodeJpeg()), at the cost of the changed tiles plus a comparison of the picture.
//
// libjpeg-turbo's libjpeg API rather than TurboJPEG: Debian 12's TurboJPEG (2.1) cannot set a
// restart interval. Ownership: encode() returns a JPEG the caller may share (immutable).
// Thread-safety: one encoder is used from one thread at a time; encodeJpeg() is reentrant.

#include <cstdint>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"

namespace ftd::drivers {

class JpegEncoder {
  public:
    // Requires 1 <= quality <= 100 (clamped otherwise).
    explicit JpegEncoder(int quality);
    ~JpegEncoder();
    JpegEncoder(const JpegEncoder &) = delete;
    JpegEncoder &operator=(const JpegEncoder &) = delete;

    // The JPEG of `bgr` (CV_8UC3, any size up to 65500 x 65500, any step). A picture of another
    // size than the last starts afresh. InvalidArgument for an empty picture or another type;
    // IoError with libjpeg's message when libjpeg fails.
    Result<std::shared_ptr<const std::string>> encode(const cv::Mat &bgr);
    // The same when the caller knows that `bgr` can differ from the previous picture only
    // inside `mayDiffer` (e.g. the avatar's face region): only the tiles meeting it are compared
    // (comparing the whole 640x994 avatar was 40% of the output thread). Requires that: a pixel
    // outside it that did change keeps its old JPEG bytes. A picture of another size than the
    // last starts afresh whatever `mayDiffer` says.
    Result<std::shared_ptr<const std::string>> encode(const cv::Mat &bgr, const cv::Rect &mayDiffer);

    int quality() const noexcept { return quality_; }
    // Of the last encode(): the picture's tiles, and how many of them were encoded afresh.
    int tiles() const noexcept { return tiles_; }
    int tilesEncoded() const noexcept { return tilesEncoded_; }
    // The pixel width of a tile for pictures `width` wide (a whole number of 16-pixel MCUs that
    // divides the MCU row: 5 tiles of 128 px for 640).
    static int tileWidth(int width);

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    int quality_;
    int tiles_ = 0, tilesEncoded_ = 0;
};

// The whole of `bgr` (CV_8UC3) in one go, with JpegEncoder's settings (the same restart
// interval): the reference its output is checked against. Errors as JpegEncoder::encode().
Result<std::string> encodeJpeg(const cv::Mat &bgr, int quality);

}  // namespace ftd::drivers
