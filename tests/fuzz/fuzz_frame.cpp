// Fuzz target: a raw camera frame to BGR and to grey (drivers::convertToBgr/convertToGrey), the
// path every captured frame takes; MJPEG goes through OpenCV's JPEG decoder (libjpeg).
// Input: an 8-byte header, then the pixel data (for MJPEG: the JPEG):
//   byte 0      pixel format (index into kAllPixelFormats, modulo their count)
//   byte 1      bit 0: NV12 with its UV plane apart (ImageView::uv)
//   bytes 2..3  width, little-endian      bytes 4..5  height
//   bytes 6..7  stride; 0 = packed (no padding)
// The harness keeps the view's documented preconditions (the bytes are there, a separate UV
// plane is stride * height / 2 long); everything else is the converter's to reject.
#include <cstdlib>
#include <cstring>
#include <vector>

#include "drivers/camera/convert.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    using namespace ftd::drivers;
    if (size < 8) return 0;
    constexpr std::size_t kFormats = sizeof kAllPixelFormats / sizeof kAllPixelFormats[0];
    ImageView v;
    v.format = kAllPixelFormats[data[0] % kFormats];
    const bool separateUv = (data[1] & 1) != 0;
    v.width = data[2] | (data[3] << 8);
    v.height = data[4] | (data[5] << 8);
    const std::size_t stride = data[6] | (data[7] << 8);
    v.stride = stride != 0 ? stride : packedStride(v.format, v.width);
    // The pixels in a buffer of their own, exactly as long, so ASan sees any read past them.
    std::vector<std::uint8_t> pixels(data + 8, data + size);
    std::vector<std::uint8_t> uv;
    v.data = pixels.data();
    v.bytes = pixels.size();
    if (v.format == PixelFormat::Nv12 && separateUv && v.height > 0) {
        const std::size_t yBytes = v.stride * static_cast<std::size_t>(v.height);
        const std::size_t uvBytes = v.stride * static_cast<std::size_t>(v.height / 2);
        if (pixels.size() < yBytes + uvBytes) return 0;
        uv.assign(pixels.begin() + static_cast<std::ptrdiff_t>(yBytes), pixels.end());
        pixels.resize(yBytes);
        v.data = pixels.data();
        v.bytes = pixels.size();
        v.uv = uv.data();
    }
    cv::Mat out;
    if (convertToBgr(v, out)) {
        if (out.type() != CV_8UC3 || out.cols != v.width || out.rows != v.height) std::abort();
        if (!convertToBgr(v, out)) std::abort();  // again into the same Mat: the reuse path
    }
    cv::Mat grey;
    if (convertToGrey(v, grey)) {
        if (grey.type() != CV_8UC1 || grey.cols != v.width || grey.rows != v.height) std::abort();
    }
    return 0;
}
