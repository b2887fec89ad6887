#!/usr/bin/env bash
# Checks a built tissuetrack .deb: files where Debian puts them, the configuration as conffiles,
# Depends filled by dpkg-shlibdeps with Debian packages, the maintainer scripts, and that the
# unpacked binary runs with the unpacked configuration and data.
#   deploy/package/check-package.sh tissuetrack_<version>_amd64.deb
set -euo pipefail

deb=${1:?usage: check-package.sh PACKAGE.deb}
[ -f "$deb" ] || { echo "check-package: no package file '$deb'" >&2; exit 1; }
failures=0
fail() { echo "check-package: FAIL: $*" >&2; failures=$((failures + 1)); }
ok() { echo "check-package: ok: $*"; }

name=$(basename "$deb")
[[ $name =~ ^tissuetrack_[0-9]+\.[0-9]+\.[0-9]+_amd64\.deb$ ]] && ok "file name $name" || fail "file name '$name' is not tissuetrack_<version>_amd64.deb"

# --- control: fields, Depends, conffiles, scripts -------------------------------------------------
field() { dpkg-deb -f "$deb" "$1"; }
[ "$(field Package)" = tissuetrack ] && ok "Package: tissuetrack" || fail "Package is '$(field Package)'"
[ "$(field Architecture)" = amd64 ] && ok "Architecture: amd64" || fail "Architecture is '$(field Architecture)'"
depends=$(field Depends)
if [ -z "$depends" ]; then
  fail "Depends is empty (dpkg-shlibdeps did not run?)"
else
  ok "Depends: $depends"
  # Every dependency is a package that Debian's archive (apt's lists) or this machine knows.
  for dep in $(echo "$depends" | tr ',' '\n' | sed 's/(.*)//; s/|.*//; s/ //g'); do
    if dpkg-query -W "$dep" >/dev/null 2>&1 || apt-cache show --no-all-versions "$dep" >/dev/null 2>&1; then :; else
      fail "Depends names '$dep', which is not a Debian package known here"
    fi
  done
  for lib in libc6 libstdc++6 libyaml-cpp0.7 libddsc0debian adduser; do
    grep -q "\b$lib\b" <<<"$depends" && ok "Depends has $lib" || fail "Depends lacks $lib: $depends"
  done
fi

control=$(mktemp -d)
unpacked=$(mktemp -d)
trap 'rm -rf "$control" "$unpacked"' EXIT
dpkg-deb -e "$deb" "$control"
for s in postinst prerm postrm; do
  [ -x "$control/$s" ] && ok "maintainer script $s" || fail "no executable $s"
done
grep -q "systemd-sysusers tissuetrack.conf" "$control/postinst" && ok "postinst creates the system user" || fail "postinst does not create the user"
grep -qw openssl <<<"$(field Recommends)" && ok "Recommends openssl (make-pki.sh)" || fail "Recommends lacks openssl: '$(field Recommends)'"

# --- data: where Debian puts things ---------------------------------------------------------------
listing=$(dpkg-deb -c "$deb" | awk '{ print $6 $7 $8 }')   # path, or path->target for links
has() { grep -qxF "$1" <<<"$listing" && ok "ships $1" || fail "does not ship $1"; }
has ./usr/bin/tissuetrack
has ./etc/tissuetrack/node.yaml
has ./etc/tissuetrack/tasks.yaml
has ./etc/tissuetrack/cyclonedds.xml
has ./etc/tissuetrack/devices/uvc_webcam.yaml
has ./etc/default/tissuetrack-node
has ./usr/share/tissuetrack/phantoms/kidney.off
has ./usr/share/tissuetrack/labels/kidney.yaml
has ./usr/share/tissuetrack/scenes/kidney.yaml
has ./lib/systemd/system/tissuetrack-node.service
has ./usr/lib/sysusers.d/tissuetrack.conf
has ./usr/share/doc/tissuetrack/deployment.md
has ./usr/share/tissuetrack/security/make-pki.sh
has ./etc/tissuetrack/cyclonedds-security.xml
has ./var/lib/tissuetrack/
for d in phantoms labels scenes cameras; do has "./etc/tissuetrack/$d->../../usr/share/tissuetrack/$d"; done
# Nothing outside Debian's places, nothing from a build machine.
stray=$(grep -vE '^\./$|^\./(usr/bin|usr/share/tissuetrack|usr/share/doc/tissuetrack|etc/tissuetrack|etc/default|lib/systemd/system|usr/lib/sysusers.d|var/lib/tissuetrack)(/|$|->)|^\./(usr|usr/share|usr/share/doc|usr/lib|etc|lib|lib/systemd|var|var/lib)/$' <<<"$listing" || true)
[ -z "$stray" ] && ok "no file outside the Debian layout" || fail "files outside the Debian layout: $stray"

# Conffiles: exactly the regular files under /etc.
etc_files=$(dpkg-deb -c "$deb" | awk '$1 ~ /^-/ && $6 ~ /^\.\/etc\// { sub(/^\./, "", $6); print $6 }' | sort)
conffiles=$(sort "$control/conffiles" 2>/dev/null || true)
if [ -n "$etc_files" ] && [ "$etc_files" = "$conffiles" ]; then
  ok "conffiles list all $(wc -l <<<"$conffiles") files under /etc"
else
  fail "conffiles and the files under /etc differ: $(diff <(echo "$etc_files") <(echo "$conffiles") | grep '^[<>]' | tr '\n' ' ')"
fi

# --- the unpacked binary with the unpacked configuration and data ---------------------------------
dpkg-deb -x "$deb" "$unpacked"
bin=$unpacked/usr/bin/tissuetrack
file "$bin" | grep -q "stripped" && ! file "$bin" | grep -q "not stripped" && ok "binary is stripped" || fail "binary is not stripped: $(file "$bin")"
"$bin" --help >/dev/null && ok "tissuetrack --help runs" || fail "tissuetrack --help failed"
"$bin" check-system | grep -q "^kernel" && ok "tissuetrack check-system runs" || fail "tissuetrack check-system printed no kernel line"
pki_script=$unpacked/usr/share/tissuetrack/security/make-pki.sh
[ -x "$pki_script" ] && [ "$(dpkg-deb -c "$deb" | awk '$6 == "./usr/share/tissuetrack/security/make-pki.sh" { print $1 }')" = -rwxr-xr-x ] \
  && ok "make-pki.sh is executable (rwxr-xr-x)" || fail "/usr/share/tissuetrack/security/make-pki.sh is not -rwxr-xr-x"
cmp -s "$pki_script" "$(dirname "${BASH_SOURCE[0]}")/../security/make-pki.sh" && ok "make-pki.sh is the source tree's" \
  || fail "the packaged make-pki.sh differs from deploy/security/make-pki.sh"
[ -f "$unpacked/etc/tissuetrack/phantoms/kidney.off" ] && ok "/etc/tissuetrack/phantoms resolves into /usr/share/tissuetrack" \
  || fail "/etc/tissuetrack/phantoms does not resolve"
# The installed configuration and the shipped phantom make a model: materials.yaml and prepare.yaml
# from /etc, the surface through the /etc link into /usr/share.
if TISSUETRACK_CONFIG_DIR=$unpacked/etc/tissuetrack "$bin" prepare "$unpacked/etc/tissuetrack/phantoms/kidney.off" \
     --out "$unpacked/kidney.ttm" >"$unpacked/prepare.log" 2>&1 && [ -s "$unpacked/kidney.ttm" ]; then
  ok "tissuetrack prepare with the installed configuration made $(stat -c %s "$unpacked/kidney.ttm") bytes"
else
  fail "tissuetrack prepare with the installed configuration failed: $(tail -5 "$unpacked/prepare.log")"
fi

# Without a source tree beside it (as on the box) the binary reads /etc/tissuetrack: check-system
# names the node.yaml it chose. The sources are hidden in a mount namespace of this command only.
sources=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
if [ "$(id -u)" -eq 0 ] && command -v unshare >/dev/null 2>&1 && unshare --mount true 2>/dev/null; then
  chosen=$(unshare --mount --propagation private sh -c 'mount -t tmpfs none "$1" && "$2" check-system' sh "$sources" "$bin" |
           sed -n 's/^tuning of this box for \(.*\) (.*/\1/p')
  [ "$chosen" = /etc/tissuetrack/node.yaml ] && ok "without the source tree the binary reads $chosen" \
    || fail "without the source tree the binary reads '$chosen', not /etc/tissuetrack/node.yaml"
else
  echo "check-package: SKIPPED: the /etc/tissuetrack fallback check needs root and unshare (a mount namespace)"
fi

size=$(stat -c %s "$deb")
echo "check-package: $name, $((size / 1024)) KiB, $(dpkg-deb -f "$deb" Installed-Size) KiB installed"
if [ "$failures" -ne 0 ]; then
  echo "check-package: $failures check(s) failed" >&2
  exit 1
fi
echo "check-package: all checks passed"
