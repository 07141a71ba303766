#!/usr/bin/env bash
# Installs the packages built by scripts/package.sh on this machine, checks what a kiosk
# gets, runs the installed daemon as its own user on a replay, then purges the packages.
# Needs root (apt-get). Usage: scripts/check-package.sh [--keep] [DIR]   (default build/release)
#   --keep  leave the packages installed afterwards
# Checks: apt resolves every dependency from Debian's archive; the files land where the unit and
# the config expect them (ftd: daemon, ftd-probe, config, unit; ftd-tools: the offline
# programs; ftd-dbg: the debug files of their build-ids); the programs are stripped, have man
# pages and answer --version; /etc/ftd-puppet/ftd-puppet.json is a conffile; the postinst made
# the system user ftd-puppet in the video group, and a reinstall says nothing about it;
# `systemd-analyze verify` accepts the unit, which has RestartPreventExitStatus=2; the installed
# ftd-puppet validates the shipped config and drives the Mona Lisa from a replay of cap13 as that
# user; purge removes the files, /var/lib/ftd-puppet and the user, and keeps no half state.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
keep=0
dir="$root/build/release"
for a in "$@"; do
    case "$a" in
        --keep) keep=1 ;;
        -h|--help) sed -n '2,/^set -euo/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0 ;;
        *) dir=$a ;;
    esac
done
debs=()
for p in ftd ftd-tools ftd-dbg; do
    d=$(ls -t "$dir"/${p}_*.deb 2>/dev/null | head -1 || true)
    [ -n "$d" ] || { echo "check-package: no $dir/${p}_*.deb (run scripts/package.sh first)" >&2; exit 2; }
    debs+=("$(realpath "$d")")
done
[ "$(id -u)" = 0 ] || { echo "check-package: needs root (apt-get install)" >&2; exit 2; }
fail() { echo "FAIL: $*" >&2; exit 1; }
ok() { echo "ok: $*"; }

for d in "${debs[@]}"; do
    echo "== $d"
    dpkg-deb --info "$d" | sed -n '/Package:/,/Description:/p'
done
apt-get install -y -q "${debs[@]}" >/tmp/ftd-check-package.log 2>&1 || { cat /tmp/ftd-check-package.log; fail "apt-get install"; }
ok "installed with their dependencies"
cleanup() { [ "$keep" = 1 ] || apt-get purge -y -q ftd ftd-tools ftd-dbg >/dev/null 2>&1 || true; }
trap cleanup EXIT

for f in /usr/bin/ftd-puppet /usr/bin/ftd-train /usr/bin/ftd-synth /etc/ftd-puppet/ftd-puppet.json \
         /lib/systemd/system/ftd-puppet.service /usr/share/doc/ftd/config-README.md; do
    [ -e "$f" ] || fail "$f is not installed"
done
ok "files in place: ftd $(dpkg -L ftd | grep -c -v '/$'), ftd-tools $(dpkg -L ftd-tools | grep -c -v '/$'), ftd-dbg $(dpkg -L ftd-dbg | grep -c -v '/$') files"
version=$(dpkg-query -W -f='${Version}' ftd)
for p in ftd-puppet ftd-probe ftd-train ftd-eval ftd-synth ftd-track ftd-fap; do
    exe=/usr/bin/$p
    [ -x "$exe" ] || fail "$exe missing"
    file -b "$exe" | grep -q ", stripped" || fail "$exe is not stripped: $(file -b "$exe")"
    [ -f "/usr/share/man/man1/$p.1.gz" ] || fail "no man page for $p"
    out=$("$exe" --version) && [ "$out" = "$p ${version%-*}" ] || fail "$p --version: '$out'"
    id=$(readelf -n "$exe" | sed -n 's/.*Build ID: \([0-9a-f]*\).*/\1/p')
    [ -f "/usr/lib/debug/.build-id/${id:0:2}/${id:2}.debug" ] || fail "ftd-dbg has no debug file for $p ($id)"
done
ok "7 programs: stripped, man pages, --version ${version%-*}, debug files by build-id in ftd-dbg"
grep -qx "RestartPreventExitStatus=2" /lib/systemd/system/ftd-puppet.service || fail "the unit lacks RestartPreventExitStatus=2"
ok "the unit does not restart after exit 2"
out=$(apt-get install -y -q --reinstall "${debs[0]}" 2>&1) || { echo "$out"; fail "reinstall"; }
if grep -iE "adduser|already (exists|a member)|warning" <<<"$out"; then fail "the reinstall complained"; fi
ok "reinstall: no complaint from adduser"
dpkg-query -W -f='${Conffiles}\n' ftd | grep -q "/etc/ftd-puppet/ftd-puppet.json" || fail "the config is not a conffile"
ok "/etc/ftd-puppet/ftd-puppet.json is a conffile"
id ftd-puppet >/dev/null 2>&1 || fail "no user ftd-puppet"
id -nG ftd-puppet | tr ' ' '\n' | grep -qx video || fail "ftd-puppet is not in the video group"
ok "user: $(id ftd-puppet)"
out=$(systemd-analyze verify /lib/systemd/system/ftd-puppet.service 2>&1 || true)
# Without systemd as PID 1 (a container) verify still parses the unit; any complaint fails.
[ -z "$out" ] || { echo "$out"; fail "systemd-analyze verify"; }
ok "systemd-analyze verify: no complaints"
/usr/bin/ftd-puppet --help | grep -q -- "--config" || fail "ftd-puppet --help"

# A run of the installed daemon, as its user, with the shipped config and a model of our own.
data="$root/.cache/data"
model="$root/build/dev/test-models/franck.ftd"
[ -f "$model" ] || model=$(ls -t "$root"/out/demo/*.ftd "$root"/.cache/models/*.ftd 2>/dev/null | head -1 || true)
if [ -f "$data/cap13_edit2.mp4" ] && [ -n "$model" ] && [ -f "$model" ]; then
    mkdir -p /var/lib/ftd-puppet
    install -m 0644 "$model" /var/lib/ftd-puppet/model.ftd
    install -m 0644 "$data/joconde.jpg" /var/lib/ftd-puppet/target.jpg
    install -m 0644 "$data/cap13_edit2.mp4" /var/lib/ftd-puppet/clip.mp4
    chown -R ftd-puppet:ftd-puppet /var/lib/ftd-puppet
    runuser -u ftd-puppet -- /usr/bin/ftd-puppet --config /etc/ftd-puppet/ftd-puppet.json \
        --set avatar.model=/var/lib/ftd-puppet/model.ftd --set avatar.target=/var/lib/ftd-puppet/target.jpg --check \
        | grep -q ": ok$" || fail "the shipped config does not validate"
    runuser -u ftd-puppet -- /usr/bin/ftd-puppet --config /etc/ftd-puppet/ftd-puppet.json \
        --set avatar.model=/var/lib/ftd-puppet/model.ftd --set avatar.target=/var/lib/ftd-puppet/target.jpg \
        --source "replay:/var/lib/ftd-puppet/clip.mp4?realtime=1&last=124" --port 0 \
        --fap /var/lib/ftd-puppet/run.fap >/tmp/ftd-check-run.log 2>&1 || { cat /tmp/ftd-check-run.log; fail "the installed daemon failed"; }
    grep -q -- "-> driving" /tmp/ftd-check-run.log || { cat /tmp/ftd-check-run.log; fail "never drove the target"; }
    [ "$(stat -c %U /var/lib/ftd-puppet/run.fap)" = ftd-puppet ] || fail "run.fap not written by ftd-puppet"
    ok "the installed daemon ran as ftd-puppet: $(grep 'stopped in' /tmp/ftd-check-run.log | sed 's/.*stopped/stopped/')"
else
    echo "skip: no clip or model for a run (scripts/fetch-data.sh, then build the dev model fixture)"
fi

if [ "$keep" = 0 ]; then
    trap - EXIT
    apt-get purge -y -q ftd ftd-tools ftd-dbg >/dev/null 2>&1 || fail "apt-get purge"
    [ ! -e /usr/bin/ftd-puppet ] && [ ! -e /usr/bin/ftd-train ] && [ ! -e /etc/ftd-puppet/ftd-puppet.json ] || fail "purge left files"
    for p in ftd ftd-tools ftd-dbg; do
        dpkg -s "$p" >/dev/null 2>&1 && fail "dpkg still knows $p after purge"
    done
    [ ! -e /var/lib/ftd-puppet ] || fail "purge left /var/lib/ftd-puppet"
    getent passwd ftd-puppet >/dev/null && fail "purge left the user ftd-puppet"
    getent group ftd-puppet >/dev/null && fail "purge left the group ftd-puppet"
    ok "purged: files, /var/lib/ftd-puppet, the user and group ftd-puppet"
fi
echo "== check-package: all passed"
