#pragma once
// The project's one version string, from project(VERSION) in the top-level CMakeLists.txt
// (e.g. "0.1.0"): what every program's --version prints, /status.json's "version" and the
// label of /metrics' ftd_build_info. Thread-safe (a constant).

namespace ftd {

const char *version() noexcept;

}  // namespace ftd
