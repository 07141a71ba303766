// Fuzz target: the fault-injection spec (drivers::parseFaultSpec). A spec it accepts prints
// (toString) to canonical text that parses back to the same spec, as fault_spec.hpp promises.
#include <cstdlib>
#include <string_view>

#include "drivers/faults/fault_spec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    using namespace ftd::drivers;
    auto spec = parseFaultSpec(std::string_view(reinterpret_cast<const char *>(data), size));
    if (!spec) return 0;
    const std::string text = spec->toString();
    auto again = parseFaultSpec(text);
    if (!again || again->toString() != text) std::abort();
    if (spec->empty() != again->empty()) std::abort();
    return 0;
}
