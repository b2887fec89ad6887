#!/usr/bin/env bash
# Verifies tissuetrack-node.service as systemd reads it: `systemd-analyze verify` in a scratch root
# holding this machine's units, the unit and the executable at its installed path, with no error or
# warning (an unknown or misspelt key is only a warning there); then that the settings the edge box
# relies on are present and that systemd-sysusers accepts the user declaration.
#   deploy/systemd/verify-unit.sh TISSUETRACK_EXECUTABLE
# Exit 77 (ctest SKIP_RETURN_CODE) when systemd's tools are not installed.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
exe=${1:?usage: verify-unit.sh TISSUETRACK_EXECUTABLE}
unit=$here/tissuetrack-node.service

for tool in systemd-analyze systemd-sysusers; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "SKIPPED: $tool is not installed (Debian package systemd)"
    exit 77
  fi
done

root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
mkdir -p "$root/lib/systemd/system" "$root/usr/bin" "$root/etc"
cp -a /lib/systemd/system/. "$root/lib/systemd/system/"
cp "$unit" "$root/lib/systemd/system/"
cp "$exe" "$root/usr/bin/tissuetrack"

failures=0
out=$(systemd-analyze verify --root="$root" "$root/lib/systemd/system/tissuetrack-node.service" 2>&1) && rc=0 || rc=$?
if [ "$rc" -ne 0 ] || [ -n "$out" ]; then
  echo "verify-unit: FAIL: systemd-analyze verify (exit $rc): $out" >&2
  failures=$((failures + 1))
else
  echo "verify-unit: ok: systemd-analyze verify passes without a warning"
fi

# What the service must keep (docs/deployment.md): supervision, real-time limits, hardening.
for setting in 'Type=notify' 'WatchdogSec=' 'Restart=on-failure' 'StartLimitIntervalSec=' 'StartLimitBurst=' \
               'User=tissuetrack' 'LimitRTPRIO=' 'LimitMEMLOCK=infinity' 'CPUAffinity=' 'NoNewPrivileges=yes' \
               'ProtectSystem=strict' 'ProtectHome=yes' 'PrivateTmp=yes' 'DevicePolicy=closed' \
               'DeviceAllow=char-video4linux rw' 'StateDirectory=tissuetrack'; do
  if grep -q "^$setting" "$unit"; then echo "verify-unit: ok: $setting"; else
    echo "verify-unit: FAIL: the unit lacks $setting" >&2
    failures=$((failures + 1))
  fi
done
# Settings that would break the real-time set-up.
for setting in 'RestrictRealtime=yes' 'MemoryDenyWriteExecute=yes' 'PrivateDevices=yes'; do
  if grep -q "^$setting" "$unit"; then
    echo "verify-unit: FAIL: $setting refuses what the node needs (SCHED_FIFO, cameras)" >&2
    failures=$((failures + 1))
  fi
done
# LimitRTPRIO covers the highest priority of the task table.
need=$(awk '/^ *priority:/ { if ($2 > m) m = $2 } END { print m }' "$here/../../config/tasks.yaml")
have=$(sed -n 's/^LimitRTPRIO=//p' "$unit")
if [ -n "$need" ] && [ "$have" -ge "$need" ]; then echo "verify-unit: ok: LimitRTPRIO=$have covers priority $need"; else
  echo "verify-unit: FAIL: LimitRTPRIO=$have is below the task table's priority $need" >&2
  failures=$((failures + 1))
fi

# CPUAffinity holds every CPU that the task table and the node's FEM worker are pinned to.
config=$here/../../config
affinity=" $(sed -n 's/^CPUAffinity=//p' "$unit") "
for cpu in $( (awk '/^ *cpu:/ { if ($2 >= 0) print $2 }' "$config/tasks.yaml"; awk '/^ *worker_cpu:/ { if ($2 >= 0) print $2 }' "$config/node.yaml") | sort -un); do
  if [[ $affinity == *" $cpu "* ]]; then echo "verify-unit: ok: CPUAffinity has CPU $cpu"; else
    echo "verify-unit: FAIL: CPUAffinity=${affinity# } lacks CPU $cpu of the task table" >&2
    failures=$((failures + 1))
  fi
done

# The user the unit runs as is the one the package's sysusers file creates.
mkdir -p "$root/usr/lib/sysusers.d"
cp "$here/tissuetrack.sysusers" "$root/usr/lib/sysusers.d/tissuetrack.conf"
if sysusers=$(systemd-sysusers --dry-run --root="$root" tissuetrack.conf 2>&1) && grep -q "tissuetrack" <<<"$sysusers"; then
  echo "verify-unit: ok: systemd-sysusers would create: $(tr '\n' ' ' <<<"$sysusers")"
else
  echo "verify-unit: FAIL: systemd-sysusers refused tissuetrack.conf: $sysusers" >&2
  failures=$((failures + 1))
fi

[ "$failures" -eq 0 ] && echo "verify-unit: all checks passed" || { echo "verify-unit: $failures check(s) failed" >&2; exit 1; }
