// Fuzz target: the .ftd model file as read from disk (parseModel on the raw bytes): the header
// checks (magic, version, size, CRC-32). Mutations rarely keep the checksum right, so the payload
// parser behind it has its own target, fuzz_model_payload.cpp; both share checkLoadedModel().
#include "tests/fuzz/model_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    ftd::fuzz::checkLoadedModel(
        std::string_view(reinterpret_cast<const char *>(data), size));
    return 0;
}
