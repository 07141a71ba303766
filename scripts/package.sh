#!/usr/bin/env bash
# Builds the device package: a Release build installed under /usr, packed by CPack into a .deb
# whose dependencies are the Debian runtime packages (dpkg-shlibdeps). Usage: scripts/package.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
cmake --preset release -DCMAKE_INSTALL_PREFIX=/usr -DCMAKE_INSTALL_SYSCONFDIR=/etc -DFTD_BUILD_TESTS=OFF -DFTD_BUILD_BENCHMARKS=OFF
cmake --build --preset release -j"$(nproc)"
(cd build/release && cpack -G DEB)
ls -l build/release/*.deb
