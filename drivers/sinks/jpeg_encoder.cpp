#include "drivers/sinks/jpeg_encoder.hpp"

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <utility>
#include <vector>

#include <jpeglib.h>

namespace ftd::drivers {

namespace {

constexpr int kMcu = 16;  // 4:2:0: an MCU is 16x16 pixels

// libjpeg reports a fatal error through error_exit, whose default ends the process: this one
// keeps the message and jumps back to the call (compress()).
struct ErrorManager {
    jpeg_error_mgr pub;
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX];
};

void onError(j_common_ptr c) {
    auto *e = reinterpret_cast<ErrorManager *>(c->err);
    (*c->err->format_message)(c, e->message);
    std::longjmp(e->jump, 1);
}

void onMessage(j_common_ptr, int) {}  // warnings: a compressor has none worth a log line

// Output into a vector that keeps its capacity from one picture to the next.
struct VectorDestination {
    jpeg_destination_mgr pub;
    std::vector<unsigned char> *out = nullptr;
};

void initDestination(j_compress_ptr c) {
    auto *d = reinterpret_cast<VectorDestination *>(c->dest);
    d->out->resize(std::max<std::size_t>(d->out->capacity(), 65536));
    d->pub.next_output_byte = d->out->data();
    d->pub.free_in_buffer = d->out->size();
}

boolean emptyOutput(j_compress_ptr c) {  // called when the buffer is full
    auto *d = reinterpret_cast<VectorDestination *>(c->dest);
    const std::size_t used = d->out->size();
    d->out->resize(used * 2);
    d->pub.next_output_byte = d->out->data() + used;
    d->pub.free_in_buffer = d->out->size() - used;
    return TRUE;
}

void termDestination(j_compress_ptr c) {
    auto *d = reinterpret_cast<VectorDestination *>(c->dest);
    d->out->resize(d->out->size() - d->pub.free_in_buffer);
}

struct Compressor {
    jpeg_compress_struct cinfo{};
    ErrorManager error{};
    VectorDestination destination{};
    bool created = false;

    Compressor() {
        cinfo.err = jpeg_std_error(&error.pub);
        error.pub.error_exit = onError;
        error.pub.emit_message = onMessage;
        if (setjmp(error.jump)) return;  // out of memory: compress() then fails
        jpeg_create_compress(&cinfo);
        destination.pub.init_destination = initDestination;
        destination.pub.empty_output_buffer = emptyOutput;
        destination.pub.term_destination = termDestination;
        cinfo.dest = &destination.pub;
        created = true;
    }
    ~Compressor() {
        if (created) jpeg_destroy_compress(&cinfo);
    }
    Compressor(const Compressor &) = delete;
    Compressor &operator=(const Compressor &) = delete;
};

// A baseline JPEG of `rows` x `cols` BGR pixels at `pixels` (`step` bytes a line) into `out`,
// with a restart marker every `restartMcus` MCUs. Only trivially destructible locals live here:
// libjpeg's errors longjmp back to the setjmp.
bool compress(Compressor &k, const unsigned char *pixels, int cols, int rows, std::size_t step,
              int quality, int restartMcus, std::vector<unsigned char> *out) {
    if (!k.created) {
        std::snprintf(k.error.message, sizeof k.error.message, "libjpeg: out of memory");
        return false;
    }
    jpeg_compress_struct *c = &k.cinfo;
    k.destination.out = out;
    if (setjmp(k.error.jump)) {
        jpeg_abort_compress(c);
        return false;
    }
    c->image_width = static_cast<JDIMENSION>(cols);
    c->image_height = static_cast<JDIMENSION>(rows);
    c->input_components = 3;
    c->in_color_space = JCS_EXT_BGR;
    jpeg_set_defaults(c);  // YCbCr 4:2:0, the standard Huffman tables (no optimize_coding)
    jpeg_set_quality(c, quality, TRUE);
    c->dct_method = JDCT_ISLOW;
    c->restart_interval = static_cast<unsigned int>(restartMcus);
    jpeg_start_compress(c, TRUE);
    JSAMPROW lines[kMcu];
    while (c->next_scanline < c->image_height) {
        JDIMENSION n = 0;
        for (; n < kMcu && c->next_scanline + n < c->image_height; ++n) {
            lines[n] = const_cast<JSAMPROW>(pixels + (c->next_scanline + n) * step);
        }
        jpeg_write_scanlines(c, lines, n);
    }
    jpeg_finish_compress(c);
    return true;
}

// The layout of a JPEG that compress() wrote: the bytes up to the end of the SOS segment
// (`headerEnd`), then the entropy-coded segments between the restart markers, each [begin, end).
// False when it is not laid out so (not expected from libjpeg).
bool splitScan(const std::vector<unsigned char> &j, std::size_t &headerEnd,
               std::vector<std::pair<std::size_t, std::size_t>> &segments) {
    segments.clear();
    const std::size_t n = j.size();
    if (n < 4 || j[0] != 0xFF || j[1] != 0xD8) return false;
    std::size_t i = 2;
    while (true) {
        if (i + 4 > n || j[i] != 0xFF) return false;
        const unsigned char marker = j[i + 1];
        const std::size_t length = (static_cast<std::size_t>(j[i + 2]) << 8) | j[i + 3];
        i += 2 + length;
        if (marker == 0xDA) break;  // SOS: the scan follows
    }
    headerEnd = i;
    std::size_t begin = i;
    while (i + 1 < n) {
        if (j[i] != 0xFF) {
            ++i;
            continue;
        }
        const unsigned char next = j[i + 1];
        if (next == 0x00 || next == 0xFF) {  // a stuffed 0xFF in the data, or a fill byte
            i += next == 0x00 ? 2 : 1;
            continue;
        }
        if (next >= 0xD0 && next <= 0xD7) {
            segments.emplace_back(begin, i);
            i += 2;
            begin = i;
            continue;
        }
        if (next == 0xD9) {
            segments.emplace_back(begin, i);
            return true;
        }
        return false;
    }
    return false;
}

Result<void> checkPicture(const cv::Mat &bgr) {
    if (bgr.empty()) return makeError(ErrorCode::InvalidArgument, "JPEG encoder: empty picture");
    if (bgr.type() != CV_8UC3)
        return makeError(ErrorCode::InvalidArgument,
                         "JPEG encoder: pictures must be 8-bit BGR, got type " + std::to_string(bgr.type()));
    if (bgr.cols > 65500 || bgr.rows > 65500)
        return makeError(ErrorCode::InvalidArgument, "JPEG encoder: picture larger than 65500 pixels");
    return {};
}

// libjpeg needs rows in memory one after the other only within a row: any step will do, but
// the pixels of a row must be contiguous (they are in any cv::Mat of CV_8UC3).
Result<void> run(Compressor &k, const cv::Mat &bgr, int quality, int restartMcus,
                 std::vector<unsigned char> &out) {
    if (!compress(k, bgr.data, bgr.cols, bgr.rows, bgr.step[0], quality, restartMcus, &out))
        return makeError(ErrorCode::IoError, std::string("JPEG encoder: ") + k.error.message);
    return {};
}

int tileMcusFor(int width) {
    const int mcus = (width + kMcu - 1) / kMcu;
    if (mcus <= 8) return mcus;
    for (int d = 8; d >= 4; --d)
        if (mcus % d == 0) return d;
    return mcus;  // no divisor from 4 to 8: a tile is a whole MCU row
}

}  // namespace

int JpegEncoder::tileWidth(int width) { return tileMcusFor(width) * kMcu; }

struct JpegEncoder::Impl {
    Compressor compressor;
    std::vector<unsigned char> buffer;
    std::vector<std::pair<std::size_t, std::size_t>> layout;
    std::string header;
    std::vector<std::string> segments;  // per tile, in scan order
    std::vector<unsigned char> changed;
    cv::Mat previous;
    std::shared_ptr<const std::string> last;
    int tileMcus = 0, tilesPerRow = 0, tileRows = 0;
};

JpegEncoder::JpegEncoder(int quality)
    : impl_(std::make_unique<Impl>()), quality_(std::clamp(quality, 1, 100)) {}

JpegEncoder::~JpegEncoder() = default;

Result<std::shared_ptr<const std::string>> JpegEncoder::encode(const cv::Mat &bgr) {
    return encode(bgr, cv::Rect(0, 0, bgr.cols, bgr.rows));
}

Result<std::shared_ptr<const std::string>> JpegEncoder::encode(const cv::Mat &bgr, const cv::Rect &mayDiffer) {
    if (auto ok = checkPicture(bgr); !ok) return ok.error();
    Impl &s = *impl_;
    const int tileW = tileWidth(bgr.cols);
    if (s.previous.size() != bgr.size()) {
        s.tileMcus = tileW / kMcu;
        s.tilesPerRow = (bgr.cols + tileW - 1) / tileW;
        s.tileRows = (bgr.rows + kMcu - 1) / kMcu;
        const int tiles = s.tilesPerRow * s.tileRows;
        if (auto ok = run(s.compressor, bgr, quality_, s.tileMcus, s.buffer); !ok) return ok.error();
        std::size_t headerEnd = 0;
        if (!splitScan(s.buffer, headerEnd, s.layout) || static_cast<int>(s.layout.size()) != tiles)
            return makeError(ErrorCode::IoError, "JPEG encoder: libjpeg's scan is not laid out as expected");
        s.header.assign(s.buffer.begin(), s.buffer.begin() + static_cast<std::ptrdiff_t>(headerEnd));
        s.segments.assign(static_cast<std::size_t>(tiles), {});
        for (int t = 0; t < tiles; ++t) {
            const auto [b, e] = s.layout[static_cast<std::size_t>(t)];
            s.segments[static_cast<std::size_t>(t)].assign(
                reinterpret_cast<const char *>(s.buffer.data() + b), e - b);
        }
        bgr.copyTo(s.previous);
        tiles_ = tilesEncoded_ = tiles;
        s.last = std::make_shared<const std::string>(s.buffer.begin(), s.buffer.end());
        return s.last;
    }

    // Which tiles differ from the previous picture.
    s.changed.assign(static_cast<std::size_t>(s.tilesPerRow * s.tileRows), 0);
    int r0 = s.tileRows, r1 = -1, c0 = s.tilesPerRow, c1 = -1;
    // Only the tiles that meet `mayDiffer` (whole tiles: a tile is encoded whole or not at all).
    const cv::Rect area = mayDiffer & cv::Rect(0, 0, bgr.cols, bgr.rows);
    const int yBegin = area.empty() ? 0 : area.y / kMcu * kMcu;
    const int yEnd = area.empty() ? 0 : std::min(bgr.rows, (area.y + area.height + kMcu - 1) / kMcu * kMcu);
    const int cBegin = area.empty() ? 0 : area.x / tileW;
    const int cEnd = area.empty() ? 0 : (area.x + area.width + tileW - 1) / tileW;
    for (int y = yBegin; y < yEnd; ++y) {
        const int r = y / kMcu;
        const unsigned char *a = bgr.ptr<unsigned char>(y), *b = s.previous.ptr<unsigned char>(y);
        for (int c = cBegin; c < cEnd; ++c) {
            unsigned char &flag = s.changed[static_cast<std::size_t>(r * s.tilesPerRow + c)];
            if (flag) continue;
            const int x0 = c * tileW, x1 = std::min(bgr.cols, x0 + tileW);
            if (std::memcmp(a + 3 * x0, b + 3 * x0, static_cast<std::size_t>(3 * (x1 - x0))) != 0) {
                flag = 1;
                r0 = std::min(r0, r);
                r1 = std::max(r1, r);
                c0 = std::min(c0, c);
                c1 = std::max(c1, c);
            }
        }
    }
    tiles_ = s.tilesPerRow * s.tileRows;
    tilesEncoded_ = 0;
    if (r1 < 0) return s.last;  // the same picture: the same JPEG

    // The rectangle of the changed tiles, encoded as a picture of its own: its tiles come out as
    // the whole picture's would (see the header), in the same scan order.
    const int x = c0 * tileW, y = r0 * kMcu;
    const cv::Rect box(x, y, std::min(bgr.cols, (c1 + 1) * tileW) - x, std::min(bgr.rows, (r1 + 1) * kMcu) - y);
    if (auto ok = run(s.compressor, bgr(box), quality_, s.tileMcus, s.buffer); !ok) return ok.error();
    std::size_t headerEnd = 0;
    const int boxTiles = (r1 - r0 + 1) * (c1 - c0 + 1);
    if (!splitScan(s.buffer, headerEnd, s.layout) || static_cast<int>(s.layout.size()) != boxTiles)
        return makeError(ErrorCode::IoError, "JPEG encoder: libjpeg's scan is not laid out as expected");
    int k = 0;
    for (int r = r0; r <= r1; ++r) {
        for (int c = c0; c <= c1; ++c, ++k) {
            const auto [b, e] = s.layout[static_cast<std::size_t>(k)];
            s.segments[static_cast<std::size_t>(r * s.tilesPerRow + c)].assign(
                reinterpret_cast<const char *>(s.buffer.data() + b), e - b);
        }
    }
    tilesEncoded_ = boxTiles;
    bgr(box).copyTo(s.previous(box));

    std::size_t bytes = s.header.size() + 2;
    for (const std::string &seg : s.segments) bytes += seg.size() + 2;
    auto out = std::make_shared<std::string>();
    out->reserve(bytes);
    out->append(s.header);
    const std::size_t tiles = s.segments.size();
    for (std::size_t t = 0; t < tiles; ++t) {
        out->append(s.segments[t]);
        out->push_back(static_cast<char>(0xFF));
        // RSTn counts 0..7 over the scan; the last segment is followed by EOI.
        out->push_back(static_cast<char>(t + 1 < tiles ? 0xD0 + (t % 8) : 0xD9));
    }
    s.last = std::move(out);
    return s.last;
}

Result<std::string> encodeJpeg(const cv::Mat &bgr, int quality) {
    if (auto ok = checkPicture(bgr); !ok) return ok.error();
    Compressor k;
    std::vector<unsigned char> out;
    if (auto ok = run(k, bgr, std::clamp(quality, 1, 100), tileMcusFor(bgr.cols), out); !ok) return ok.error();
    return std::string(out.begin(), out.end());
}

}  // namespace ftd::drivers
