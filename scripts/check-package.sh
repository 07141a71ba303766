#!/usr/bin/env bash
# Installs the device package built by scripts/package.sh on this machine, checks what a kiosk
# gets, runs the installed daemon as its own user on a replay, then purges the package.
# Needs root (apt-get). Usage: scripts/check-package.sh [--keep] [DEB]
#   --keep  leave the package installed afterwards
# Checks: apt resolves every dependency from Debian's archive; the files land where the unit and
# the config expect them; /etc/ftd-puppet/ftd-puppet.json is a conffile; the postinst made the
# system user ftd-puppet in the video group; `systemd-analyze verify` accepts the unit; the
# installed ftd-puppet validates the shipped config and drives the Mona Lisa from a replay of
# cap13 as that user; purge removes the files and keeps no half state.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
keep=0
deb=""
for a in "$@"; do
    case "$a" in
        --keep) keep=1 ;;
        -h|--help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) deb=$a ;;
    esac
done
[ -n "$deb" ] || deb=$(ls -t "$root"/build/release/ftd_*.deb 2>/dev/null | head -1 || true)
[ -n "$deb" ] && [ -f "$deb" ] || { echo "check-package: no .deb (run scripts/package.sh first)" >&2; exit 2; }
[ "$(id -u)" = 0 ] || { echo "check-package: needs root (apt-get install)" >&2; exit 2; }
deb=$(realpath "$deb")
fail() { echo "FAIL: $*" >&2; exit 1; }
ok() { echo "ok: $*"; }

echo "== $deb"
dpkg-deb --info "$deb" | sed -n '/Package:/,/Description:/p'
apt-get install -y -q "$deb" >/tmp/ftd-check-package.log 2>&1 || { cat /tmp/ftd-check-package.log; fail "apt-get install"; }
ok "installed with its dependencies"
cleanup() { [ "$keep" = 1 ] || apt-get purge -y -q ftd >/dev/null 2>&1 || true; }
trap cleanup EXIT

for f in /usr/bin/ftd-puppet /usr/bin/ftd-train /usr/bin/ftd-synth /etc/ftd-puppet/ftd-puppet.json \
         /lib/systemd/system/ftd-puppet.service /usr/share/doc/ftd/config-README.md; do
    [ -e "$f" ] || fail "$f is not installed"
done
ok "files in place: $(dpkg -L ftd | grep -c -v '/$') files"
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
    apt-get purge -y -q ftd >/dev/null 2>&1 || fail "apt-get purge"
    [ ! -e /usr/bin/ftd-puppet ] && [ ! -e /etc/ftd-puppet/ftd-puppet.json ] || fail "purge left files"
    dpkg -s ftd >/dev/null 2>&1 && fail "dpkg still knows ftd after purge"
    rm -rf /var/lib/ftd-puppet
    ok "purged"
fi
echo "== check-package: all passed"
