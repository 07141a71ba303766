// Fuzz target: the .ftd payload parser behind the checksum. The input is a payload; it is wrapped
// in a valid envelope (wrapModelPayload: magic, version, size, CRC-32) so every mutation reaches
// the field parsing (BinaryReader, FapRegressor::read) and the consistency checks.
#include "core/ftd/model.hpp"
#include "tests/fuzz/model_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    const std::string file = ftd::texture::wrapModelPayload(
        std::string_view(reinterpret_cast<const char *>(data), size));
    ftd::fuzz::checkLoadedModel(file);
    return 0;
}
