// Fuzz target: the .fap text reader (mpeg4::parseFap). Beyond "never crashes": a sequence it
// accepts is valid for writeFap(), and what writeFap() writes reads back equal (the round trip
// the tools rely on when they rewrite a file).
#include <cstdlib>
#include <sstream>
#include <string_view>

#include "core/mpeg4/fap_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    using namespace ftd::mpeg4;
    const std::string_view text(reinterpret_cast<const char *>(data), size);
    auto seq = parseFap(text, "fuzz.fap");
    if (!seq) return 0;
    std::ostringstream out;
    writeFap(out, *seq);
    auto again = parseFap(out.str(), "rewritten.fap");
    if (!again || !(*again == *seq)) std::abort();
    for (const FapFrame &f : seq->frames) (void)toFapVector(f);
    return 0;
}
