#include "common/version/version.hpp"

namespace ftd {

const char *version() noexcept { return FTD_VERSION; }

}  // namespace ftd
