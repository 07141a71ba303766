// Fuzz target: UDP FAP datagrams (firmware::decodeFapPacket), which arrive from the network. A
// packet it accepts encodes back to a datagram that decodes to the same sequence, state and FAPs.
#include <cstdlib>
#include <string>

#include "firmware/fap_outputs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    using namespace ftd::firmware;
    auto p = decodeFapPacket(std::string(reinterpret_cast<const char *>(data), size));
    if (!p) return 0;
    auto again = decodeFapPacket(encodeFapPacket(*p));
    if (!again || again->sequence != p->sequence || again->state != p->state ||
        again->faps != p->faps)
        std::abort();
    return 0;
}
