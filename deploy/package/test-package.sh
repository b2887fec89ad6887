#!/usr/bin/env bash
# ctest's package test: packs the build tree with cpack into a scratch directory and checks the .deb.
#   deploy/package/test-package.sh CPACK BUILD_DIR
# Exit 77 (ctest SKIP_RETURN_CODE) when Debian's packaging tools are not installed.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
cpack=${1:?usage: test-package.sh CPACK BUILD_DIR}
build=${2:?usage: test-package.sh CPACK BUILD_DIR}
for tool in dpkg-deb dpkg-shlibdeps; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "SKIPPED: $tool is not installed (Debian package $([ "$tool" = dpkg-deb ] && echo dpkg || echo dpkg-dev))"
    exit 77
  fi
done
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
start=$(date +%s)
"$cpack" --config "$build/CPackConfig.cmake" -B "$out" >"$out/cpack.log" 2>&1 || { cat "$out/cpack.log" >&2; exit 1; }
echo "test-package: cpack took $(( $(date +%s) - start )) s"
shopt -s nullglob
debs=("$out"/tissuetrack_*.deb)
[ ${#debs[@]} -eq 1 ] || { echo "test-package: expected one tissuetrack_*.deb, cpack made: $(ls "$out")" >&2; cat "$out/cpack.log" >&2; exit 1; }
"$here/check-package.sh" "${debs[0]}"
