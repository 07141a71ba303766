#pragma once
// Conversion of raw camera buffers (YUYV, NV12, GREY, MJPEG, BGR24, BGRX32) to BGR and grey
// cv::Mats. Every input is bounds-checked first, so a short or garbled buffer from a broken
// camera gives a ParseError, never a read past the buffer.
// Thread-safe: no shared state; distinct outputs may be converted on distinct threads.

#include <cstddef>
#include <cstdint>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "drivers/camera/pixel_format.hpp"

namespace ftd::drivers {

// A read-only view of one raw frame. The memory belongs to whoever made the view.
struct ImageView {
    PixelFormat format = PixelFormat::Bgr24;
    int width = 0;
    int height = 0;
    std::size_t stride = 0;  // bytes per line of the first plane (ignored for MJPEG)
    const std::uint8_t *data = nullptr;
    std::size_t bytes = 0;             // valid bytes from data (a JPEG's length for MJPEG)
    const std::uint8_t *uv = nullptr;  // NV12 only: the UV plane when it does not follow Y
                                       // directly (stride * height after data); same stride
};

// ParseError naming the format, size and byte counts when the view cannot hold such a frame
// (null data, odd width for YUYV/NV12, stride narrower than a line, too few bytes).
Result<void> checkView(const ImageView &view);

// Converts to 8-bit BGR (CV_8UC3). `out` is reused when it already has the right size and type
// and is not shared (so a loop converting into the same Mat does not allocate), and reallocated
// otherwise. MJPEG must decode to the view's width and height (ParseError otherwise); the size
// is read from the JPEG's frame header before decoding, so a frame claiming another size costs
// no allocation, and only JPEG data (SOI, then a frame header) goes to the decoder.
Result<void> convertToBgr(const ImageView &view, cv::Mat &out);

// Converts to 8-bit grey (CV_8UC1): the Y plane for YUV formats, a greyscale decode for MJPEG.
Result<void> convertToGrey(const ImageView &view, cv::Mat &out);

}  // namespace ftd::drivers
