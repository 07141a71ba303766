#!/usr/bin/env bash
# Builds the Debian packages: a Release build installed under /usr with the compiler and linker
# flags of dpkg-buildflags (hardening=+all: PIE, bindnow, relro, fortify, stack protector),
# packed by CPack into build/release/ftd_*.deb (the daemon), ftd-tools_*.deb (the offline
# programs) and ftd-dbg_*.deb (their debug information), with Depends from dpkg-shlibdeps, man
# pages from each program's --help (help2man) and stripped programs; then runs lintian on them
# and fails on any lintian error (warnings are listed; README.md, "Installing", says which
# remain and why).
# Usage: scripts/package.sh [--maintainer 'Name <email>'] [--no-lintian]
#   --maintainer  the packages' Maintainer (default: DEBFULLNAME/DEBEMAIL, else git's identity)
set -euo pipefail
# -h/--help prints the comment above and nothing else (no build, no install).
case "${1:-}" in -h|--help) sed -n '2,/^set -euo/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0 ;; esac
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
maintainer=()
lintian=1
while [ $# -gt 0 ]; do
    case "$1" in
        --maintainer) [ $# -ge 2 ] || { echo "package: --maintainer needs 'Name <email>'" >&2; exit 2; }
                      maintainer=(-DFTD_PACKAGE_MAINTAINER="$2"); shift 2 ;;
        --no-lintian) lintian=0; shift ;;
        *) echo "package: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
done
export DEB_BUILD_MAINT_OPTIONS="hardening=+all"
cflags=$(dpkg-buildflags --get CXXFLAGS)
cppflags=$(dpkg-buildflags --get CPPFLAGS)
ldflags=$(dpkg-buildflags --get LDFLAGS)
cmake --preset release -DCMAKE_INSTALL_PREFIX=/usr -DCMAKE_INSTALL_SYSCONFDIR=/etc \
    -DFTD_BUILD_TESTS=OFF -DFTD_BUILD_BENCHMARKS=OFF -DFTD_MAN_PAGES=ON -DFTD_SPLIT_DEBUG=ON \
    -DCMAKE_CXX_FLAGS="$cppflags $cflags" -DCMAKE_EXE_LINKER_FLAGS="$ldflags" \
    -DCMAKE_SHARED_LINKER_FLAGS="$ldflags" "${maintainer[@]}"
cmake --build --preset release -j"$(nproc)"
rm -f build/release/*.deb
(cd build/release && cpack -G DEB)
ls -l build/release/*.deb
if [ "$lintian" = 1 ]; then
    command -v lintian >/dev/null || { echo "package: lintian missing (scripts/install-deps.sh)" >&2; exit 1; }
    echo "== lintian"
    # Exit status 2 is lintian's own failure; errors are counted from its output.
    out=$(lintian --info --display-info --fail-on none build/release/*.deb 2>&1) || true
    echo "${out:-(no tags)}"
    if grep -q '^E: ' <<<"$out"; then
        echo "package: lintian reports errors" >&2
        exit 1
    fi
    echo "== lintian: no errors ($(grep -c '^W: ' <<<"$out" || true) warnings, $(grep -c '^I: ' <<<"$out" || true) info)"
fi
