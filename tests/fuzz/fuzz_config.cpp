// Fuzz target: the daemon's config (firmware::parseConfig). Input: the JSON text, then optional
// command-line overrides, each after a NUL byte ("json\0avatar.method=ftd\0http.port=1").
// The three files the config names are made once in a scratch folder (model.ftd, target.jpg,
// landmarks.dat), which is the base folder, so seeds naming them get past the file checks.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "firmware/config.hpp"

namespace {

const std::string &baseDir() {
    static const std::string dir = [] {
        char name[] = "/tmp/ftd-fuzz-config-XXXXXX";
        if (::mkdtemp(name) == nullptr) std::abort();
        for (const char *f : {"model.ftd", "target.jpg", "landmarks.dat"}) {
            std::ofstream(std::string(name) + "/" + f) << "x";
        }
        return std::string(name);
    }();
    return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    const std::string_view all(reinterpret_cast<const char *>(data), size);
    const std::size_t nul = all.find('\0');
    const std::string_view text = all.substr(0, nul);
    std::vector<std::string> overrides;
    for (std::size_t at = nul; at != std::string_view::npos && at < all.size();) {
        const std::size_t next = all.find('\0', at + 1);
        overrides.emplace_back(all.substr(at + 1, next == std::string_view::npos ? next : next - at - 1));
        at = next;
    }
    auto config = ftd::firmware::parseConfig(text, overrides, baseDir(), "fuzz.json");
    if (!config && config.error().message.rfind("config: ", 0) != 0) std::abort();  // documented
    return 0;
}
