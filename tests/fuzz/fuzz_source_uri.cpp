// Fuzz target: source URIs (drivers::parseSourceUri), as configs and command lines give them.
// A URI it accepts has a SourceConfig that validates (the parser range-checks every key).
#include <cstdlib>
#include <string_view>

#include "drivers/camera/source_uri.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    using namespace ftd::drivers;
    auto uri = parseSourceUri(std::string_view(reinterpret_cast<const char *>(data), size));
    if (!uri) return 0;
    if (!uri->config.validate()) std::abort();
    if (uri->faults) (void)uri->faults->toString();
    return 0;
}
