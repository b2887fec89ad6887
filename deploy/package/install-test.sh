#!/usr/bin/env bash
# Installs a built tissuetrack .deb into a clean Debian 12 (bookworm) root and runs what it
# installed there, as on a new edge box:
#   - the root is made by mmdebstrap from this machine's apt sources: Debian's essential packages,
#     apt, and the packages the .deb's Depends and Recommends name, resolved by apt from the archive;
#   - `apt-get install ./tissuetrack_<version>_amd64.deb` in that root (dpkg runs postinst);
#   - checks: the package is installed, postinst made the system user (member of video, owner of
#     /var/lib/tissuetrack), every conffile is in place and unmodified, /etc/tissuetrack's links
#     resolve into /usr/share/tissuetrack, the installed make-pki.sh makes a PKI from the installed
#     security profile;
#   - the installed node (`tissuetrack run`, as user tissuetrack, /etc/tissuetrack/node.yaml, data
#     from /usr/share/tissuetrack) on the simulated kidney scene for a few seconds, on a DDS domain
#     of its own, and the installed `tissuetrack console` in the same root (loopback is shared)
#     sees every topic it publishes.
#
#   deploy/package/install-test.sh [--cold] tissuetrack_<version>_amd64.deb
#
#   --cold   bootstrap the base root again even if a cached one matches (what a clean machine does)
#
# The bootstrapped base root is cached as a tarball in $TISSUETRACK_CI_CACHE (default
# /var/cache/tissuetrack-ci), keyed on the package list and the apt sources, so a later run with the
# same dependencies downloads nothing. Exit 77 with "SKIPPED: <reason>" when not root, or when the
# root must be bootstrapped and the archive is unreachable.
set -euo pipefail

start=$(date +%s)
cold=0
if [ "${1:-}" = --cold ]; then cold=1; shift; fi
deb=${1:?usage: install-test.sh [--cold] PACKAGE.deb}
suite=bookworm
cache_dir=${TISSUETRACK_CI_CACHE:-/var/cache/tissuetrack-ci}
domain=$((200 + $$ % 31))   # DDS domain of this run (200..230): no other test of the project uses these

say() { echo "install-test: $*"; }
die() { echo "install-test: FAIL: $* (after $(elapsed))" >&2; exit 1; }
skip() { echo "SKIPPED: $*"; exit 77; }
elapsed() { echo "$(( $(date +%s) - start )) s"; }

[ -f "$deb" ] || die "no package file '$deb'"
deb=$(cd "$(dirname "$deb")" && pwd)/$(basename "$deb")
dpkg-deb --info "$deb" >/dev/null 2>&1 || die "'$deb' is not a Debian package (dpkg-deb --info failed)"
[ "$(id -u)" -eq 0 ] || skip "needs root (mmdebstrap, chroot, mounts)"
for tool in mmdebstrap chroot python3; do
  command -v "$tool" >/dev/null 2>&1 || die "$tool is not installed (deploy/install-deps.sh installs it)"
done

# --- this machine's apt sources -------------------------------------------------------------------
sources=()
for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
  [ -f "$f" ] && grep -qE '^[[:space:]]*(deb[[:space:]]|Types:.*\bdeb\b)' "$f" && sources+=("$f")
done
[ ${#sources[@]} -gt 0 ] || die "no apt source in /etc/apt/sources.list or /etc/apt/sources.list.d/ (*.list, *.sources)"

# The archive's Release file of every source (deb822 and one-line forms), within 15 s each.
archive_unreachable() {
  python3 - "${sources[@]}" <<'EOF'
import re, sys, urllib.request
urls = []
for path in sys.argv[1:]:
    text = open(path).read()
    if path.endswith(".sources"):
        for stanza in re.split(r"\n\s*\n", text):
            f = dict(re.findall(r"^([A-Za-z-]+):\s*(.*)$", stanza, re.M))
            if "deb" not in f.get("Types", "").split() or f.get("Enabled", "yes") == "no":
                continue
            urls += [f"{u.rstrip('/')}/dists/{s}/InRelease" for u in f.get("URIs", "").split() for s in f.get("Suites", "").split()]
    else:
        for m in re.finditer(r"^\s*deb\s+(?:\[[^]]*\]\s+)?(\S+)\s+(\S+)", text, re.M):
            urls.append(f"{m.group(1).rstrip('/')}/dists/{m.group(2)}/InRelease")
for u in urls:
    try:
        urllib.request.urlopen(urllib.request.Request(u, method="HEAD"), timeout=15).close()
    except Exception as e:
        print(f"{u}: {e}")
        sys.exit(0)
sys.exit(1)
EOF
}

# --- the package list: what the .deb names, first of each alternative ----------------------------
package_names() {  # FIELD
  dpkg-deb -f "$deb" "$1" | tr ',' '\n' | sed 's/|.*//; s/(.*)//; s/:any//; s/[[:space:]]//g' | grep -v '^$' | sort -u
}
includes=$( (package_names Depends; package_names Recommends) | sort -u | paste -sd, -)
[ -n "$includes" ] || die "$deb has no Depends (dpkg-shlibdeps did not run?)"
key=$( { echo "v1 $suite apt"; echo "$includes"; cat "${sources[@]}"; } | sha256sum | cut -c1-16)
base=$cache_dir/install-test-$suite-$key.tar

# --- the base root: from the cache, or bootstrapped ---------------------------------------------
work=$(mktemp -d /var/tmp/tt-install-test.XXXXXX)
root=$work/root
mounted=()
started=()   # pids of the node and the console in the root
cleanup() {
  local rc=$? m p
  set +e   # every step of the clean-up runs, whatever the one before did
  for p in "${started[@]}"; do kill -KILL "$p" 2>/dev/null && wait "$p" 2>/dev/null; done
  for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do
    m=${mounted[i]}
    umount "$m" 2>/dev/null || umount -l "$m" 2>/dev/null || echo "install-test: could not unmount $m" >&2
  done
  # Never remove the root while anything is still mounted in it (the bound /dev is this machine's).
  if grep -qF " $root" /proc/self/mounts; then
    echo "install-test: mounts are left under $root; not removing it" >&2
  else
    rm -rf --one-file-system "$work"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# One run at a time reads or replaces the cache (another CI run on this machine waits here).
mkdir -p "$cache_dir" || die "cannot create the cache directory $cache_dir"
exec 9>"$cache_dir/lock"
flock 9
if [ "$cold" -eq 0 ] && [ -s "$base" ]; then
  say "base root from the cache: $base ($(( $(stat -c %s "$base") / 1048576 )) MiB)"
else
  if why=$(archive_unreachable); then skip "the archive is unreachable, and the base root must be bootstrapped ($([ "$cold" -eq 1 ] && echo --cold || echo "none cached for this package list")): $why"; fi
  say "bootstrapping a Debian $suite root with: $includes"
  bootstrap_start=$(date +%s)
  # Before mmdebstrap's clean-up the downloaded archives are still in the root: their sizes.
  if ! nice -n 10 mmdebstrap --variant=apt --format=tar --include="$includes" \
         --customize-hook="find \"\$1/var/cache/apt/archives\" -name '*.deb' -printf '%s\\n' > '$work/debs.txt'" \
         "$suite" "$work/base.tar" "${sources[@]}" >"$work/mmdebstrap.log" 2>&1; then
    tail -20 "$work/mmdebstrap.log" >&2
    die "mmdebstrap could not make the $suite root (log above; sources: ${sources[*]})"
  fi
  debs=$(awk '{ s += $1; n++ } END { printf "%d packages, %.0f MiB", n, s / 1048576 }' "$work/debs.txt" 2>/dev/null || echo "size unknown")
  say "bootstrapped in $(( $(date +%s) - bootstrap_start )) s, downloaded $debs"
  rm -f "$cache_dir"/install-test-"$suite"-*.tar   # earlier package lists
  mv "$work/base.tar" "$base.partial" && mv "$base.partial" "$base"
fi
mount_in() {  # the mount(8) arguments; the last is the mount point
  mount "$@" || die "mount $* failed"
  mounted+=("${*: -1}")
}
# The root in memory: unpacked in seconds, and gone with its unmount.
mkdir "$root"
mount_in -t tmpfs -o size=4g,mode=0755 tmpfs "$root"
tar -C "$root" --numeric-owner -xf "$base" || die "cannot unpack the base root $base"
flock -u 9
mount_in -t proc proc "$root/proc"
mount_in --bind /dev "$root/dev"
mount_in -t tmpfs -o mode=1777,size=256m tmpfs "$root/dev/shm"
root_env=(/usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8)
in_root() { chroot "$root" "${root_env[@]}" "$@"; }

# --- install -----------------------------------------------------------------------------------------
cp "$deb" "$root/tmp/"
if ! in_root apt-get install -y "/tmp/$(basename "$deb")" >"$work/apt.log" 2>&1; then
  tail -20 "$work/apt.log" >&2
  die "apt-get install of $(basename "$deb") into the clean $suite root failed (log above)"
fi
say "installed $(basename "$deb") with apt-get: $(grep -m1 'newly installed' "$work/apt.log" || echo '(no summary line)')"

failures=0
fail() { echo "install-test: FAIL: $*" >&2; failures=$((failures + 1)); }
ok() { echo "install-test: ok: $*"; }
check() {  # description, command...
  local what=$1; shift
  if "$@"; then ok "$what"; else fail "$what"; fi
}

status=$(in_root dpkg-query -W -f='${Status} ${Version}' tissuetrack 2>&1 || true)
check "dpkg: tissuetrack $status" grep -q '^install ok installed' <<<"$status"

# postinst: the system user, in video, owning the state directory; no login shell.
passwd=$(in_root getent passwd tissuetrack || true)
check "postinst created the system user: $passwd" test -n "$passwd"
IFS=: read -r _ _ uid _ _ home shell <<<"$passwd"
check "user tissuetrack is a system user (uid ${uid:-none} < 1000)" test "${uid:-1000}" -lt 1000
check "its home is /var/lib/tissuetrack (is '${home:-}')" test "${home:-}" = /var/lib/tissuetrack
check "it has no login shell (${shell:-})" grep -qE '(nologin|false)$' <<<"${shell:-}"
groups=$(in_root id -nG tissuetrack 2>&1 || true)
check "user tissuetrack is in group video (groups: $groups)" grep -qw video <<<"$groups"
owner=$(in_root stat -c %U:%G /var/lib/tissuetrack 2>&1 || true)
check "/var/lib/tissuetrack belongs to tissuetrack:tissuetrack (is $owner)" test "$owner" = tissuetrack:tissuetrack

# Conffiles: what dpkg registered is what the package declares, each in place and unmodified.
dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./conffiles | sort >"$work/declared"
in_root dpkg-query -W -f='${Conffiles}\n' tissuetrack | awk 'NF >= 2 { print $1, $2, $3 }' | sort >"$work/registered"
check "dpkg registered the $(wc -l <"$work/declared") declared conffiles" \
  diff <(awk '{ print $1 }' "$work/registered") "$work/declared"
bad=""
while read -r path sum flag; do
  if [ ! -f "$root$path" ]; then bad+=" $path (missing)"
  elif [ -n "$flag" ]; then bad+=" $path ($flag)"
  elif [ "$(md5sum <"$root$path" | cut -d' ' -f1)" != "$sum" ]; then bad+=" $path (differs from the package)"
  fi
done <"$work/registered"
check "every conffile is in place as shipped${bad:+:$bad}" test -z "$bad"
for d in phantoms labels scenes cameras; do
  check "/etc/tissuetrack/$d resolves to $(readlink "$root/etc/tissuetrack/$d")" \
    test -d "$root/etc/tissuetrack/$d/" -a -n "$(ls -A "$root/etc/tissuetrack/$d/")"
done

# The installed make-pki.sh with the installed security profile.
pki_log=$work/pki.log
if in_root /usr/share/tissuetrack/security/make-pki.sh --days 1 --install-dir /etc/tissuetrack/dds-security /tmp/pki >"$pki_log" 2>&1 &&
   grep -q 'file:/etc/tissuetrack/dds-security/identity.pem' "$root/tmp/pki/node/security.xml"; then
  ok "installed make-pki.sh made a PKI: $(tail -1 "$pki_log")"
else
  fail "installed /usr/share/tissuetrack/security/make-pki.sh failed: $(tail -3 "$pki_log")"
fi

# --- the installed node and console --------------------------------------------------------------
# Poll FILE for an events.tsv line with EVENT (and TOPIC) until the deadline (seconds).
wait_event() {  # file event topic seconds
  local until=$(( $(date +%s%N) + $4 * 1000000000 ))
  while [ "$(date +%s%N)" -lt "$until" ]; do
    [ -f "$1" ] && awk -F'\t' -v e="$2" -v t="$3" '$2 == e && (t == "" || index($0, t)) { f = 1 } END { exit !f }' "$1" && return 0
    sleep 0.1
  done
  return 1
}
console_out=$root/tmp/console
# Not through in_root: a function would run in a subshell, and $! must be the console itself.
chroot "$root" "${root_env[@]}" tissuetrack console --no-window --domain "$domain" --duration 600 --out /tmp/console >"$work/console.log" 2>&1 &
console_pid=$!
started+=("$console_pid")
if ! wait_event "$console_out/events.tsv" start "" 60; then
  cat "$work/console.log" >&2
  die "the installed console did not start within 60 s (its output above)"
fi

# As the service runs it: user tissuetrack, its state and cache in /var/lib/tissuetrack. The first
# start prepares the kidney model there. --no-rt: no SCHED_FIFO on a machine shared with others.
node_start=$(date +%s)
chroot "$root" "${root_env[@]}" env -C /var/lib/tissuetrack XDG_CACHE_HOME=/var/lib HOME=/var/lib/tissuetrack \
  setpriv --reuid=tissuetrack --regid=tissuetrack --init-groups \
  tissuetrack run --config /etc/tissuetrack/node.yaml --source sim:kidney --duration 5 --domain "$domain" \
  --no-rt --out /var/lib/tissuetrack/run >"$work/node.log" 2>&1 &
node_pid=$!
started+=("$node_pid")
wait "$node_pid" && nrc=0 || nrc=$?
started=("$console_pid")   # a reaped pid is not signalled again
if [ "$nrc" -ne 0 ]; then
  tail -30 "$work/node.log" >&2
  die "the installed node (tissuetrack run --source sim:kidney, user tissuetrack) failed (exit $nrc; its output above)"
fi
say "installed node ran for $(( $(date +%s) - node_start )) s (model preparation included)"
report=$root/var/lib/tissuetrack/run/report.json
read -r written processed frames_in <<<"$(python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); print(r["dds"]["written"], r["frames"]["processed"], r["frames"]["in"])' "$report" 2>/dev/null || echo "0 0 0")"
check "the node processed $processed of $frames_in frames and wrote $written DDS samples (report.json)" test "$written" -gt 0 -a "$processed" -gt 0
# The kidney model, meshed on first start from the shipped phantom, kept in the state directory.
model_owner=$(in_root stat -c '%U %s' /var/lib/tissuetrack/models/kidney.ttm 2>&1 || true)
check "the node prepared /var/lib/tissuetrack/models/kidney.ttm as user tissuetrack (owner, bytes: $model_owner)" \
  grep -qE '^tissuetrack [1-9][0-9]*$' <<<"$model_owner"

topics=(SurfaceModel DeformedSurface ForceLevel NodeHealth)   # CameraImage: off in the shipped publish.yaml
for t in "${topics[@]}"; do
  check "the console received $t" wait_event "$console_out/events.tsv" first_sample "tissuetrack/v1/$t" 10
done
kill -INT "$console_pid"
until=$(( $(date +%s) + 20 ))
while kill -0 "$console_pid" 2>/dev/null && [ "$(date +%s)" -lt "$until" ]; do sleep 0.1; done
if kill -0 "$console_pid" 2>/dev/null; then kill -KILL "$console_pid"; fail "the console did not stop within 20 s of SIGINT"; fi
wait "$console_pid" && crc=0 || crc=$?
started=()
check "the console exited with 0 (exit $crc)" test "$crc" -eq 0
summary=$(python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); n=s["samples"]; print(" ".join(t + "=" + str(n.get(t, 0)) for t in sys.argv[2:]), s["health"]["node"])' \
          "$console_out/summary.json" "${topics[@]}" 2>&1 || true)
say "console summary: $summary"
for t in "${topics[@]}"; do
  n=$(grep -o "\b$t=[0-9]*" <<<"$summary" | cut -d= -f2)
  check "summary.json counts ${n:-no} $t samples" test "${n:-0}" -gt 0
done
check "the console saw node tissuetrack-node" grep -q 'tissuetrack-node$' <<<"$summary"

if [ "$failures" -ne 0 ]; then
  echo "--- node output" >&2; tail -20 "$work/node.log" >&2
  echo "--- console output" >&2; tail -20 "$work/console.log" >&2
  die "$failures check(s) failed"
fi
say "all checks passed in $(elapsed)"
