// Fuzz target: the .ftd payload parser behind the checksum. The input is a payload; it is wrapped
// in a valid envelope (wrapModelPayload: magic, version, size, CRC-32) so every mutation reaches
// the field parsing (BinaryReader, FapRegressor::read) and the consistency checks. Each payload is
// tried as both versions: a global model's (1) and a localised one's (2: the regions, their
// masks, FAP lists and banks).
#include "core/ftd/model.hpp"
#include "tests/fuzz/model_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    const std::string_view payload(reinterpret_cast<const char *>(data), size);
    for (std::uint32_t version : {ftd::texture::kGlobalModelVersion, ftd::texture::kModelVersion}) {
        ftd::fuzz::checkLoadedModel(ftd::texture::wrapModelPayload(payload, version));
    }
    return 0;
}
