#!/usr/bin/env bash
# The two commands of the README.
#   deploy/quickstart.sh        install dependencies, build, run the main job on the simulated scene
#   deploy/quickstart.sh test   install dependencies, build, run every test, build and check the
#                               Debian package from a Release build without tests, install it
#                               into a clean Debian 12 root and run it there (what CI runs)
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
mode=${1:-demo}
jobs=$(nproc)

"$here/deploy/install-deps.sh"

# ccache keyed on paths relative to the checkout, so a second clone of the same commit (CI's clean
# clone) reuses the first one's objects instead of compiling for an hour on two cores.
export CCACHE_BASEDIR="$here" CCACHE_NOHASHDIR=true
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi

configure_and_build() {  # dir, build target ('all' or tests_<label>), extra cmake args...
  local dir=$1 target=$2; shift 2
  cmake -S "$here" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "${launcher[@]}" "$@"
  cmake --build "$dir" --parallel "$jobs" --target "$target"
}

case "$mode" in
  demo)
    configure_and_build build all
    # The main job: what the machine allows for real-time work, then the edge node's built-in demo
    # (`tissuetrack run` without arguments): the simulated kidney scene, recorded once into the
    # cache, replayed live for about 20 s through the whole node; the kidney model is prepared once
    # on first use. It ends with the summary; report.json, overlays and plot.png go to build/demo/run.
    mkdir -p build/demo
    build/bin/tissuetrack check-system
    exec build/bin/tissuetrack run --out build/demo/run
    ;;
  test)
    start=$(date +%s)
    configure_and_build build all
    # Timing-deadline tests measure wall-clock behaviour, so they run alone after the rest.
    (cd build && ctest --output-on-failure --no-tests=error -j "$jobs" -LE timing)
    # A timing test that fails is run once more: one burst of stalls on a shared host (46-70 ms,
    # seen on this 2-core box on every scene alike) is not the node's, while a real regression
    # fails twice. Both runs print their figures. The live and 1 kHz tests also measure the host
    # alongside (stalls, speed) and judge only runs it left inside the envelope.
    # A timing test SKIPPED for a host outside the envelope is named again at the end.
    (cd build && ctest --output-on-failure --no-tests=ignore -L timing --repeat until-pass:2) | tee build/timing-tests.log
    timing_skipped=$(sed -n 's/^[[:space:]]*[0-9]* - \(.*\) (Skipped)$/\1/p' build/timing-tests.log | tr '\n' ' ')
    # What ships: a Release build without tests or benchmarks, packed into the .deb and checked.
    rm -f build-release/tissuetrack_*.deb
    release_start=$(date +%s)
    configure_and_build build-release package -DCMAKE_BUILD_TYPE=Release -DTT_BUILD_TESTS=OFF -DTT_BUILD_BENCH=OFF
    echo "quickstart test: Release build and package in $(( $(date +%s) - release_start )) s"
    "$here/deploy/package/check-package.sh" build-release/tissuetrack_*.deb
    # The same .deb installed by apt into a clean Debian 12 root, its node and console run there.
    # A skip (not root, archive unreachable) is repeated at the end, where it cannot be missed.
    install_skipped=
    install_rc=0
    "$here/deploy/package/install-test.sh" build-release/tissuetrack_*.deb | tee build-release/install-test.log || install_rc=$?
    if [ "$install_rc" -eq 77 ]; then
      install_skipped=$(grep -m1 '^SKIPPED:' build-release/install-test.log || echo "SKIPPED: (no reason given)")
      echo "quickstart test: WARNING: the install test did not run: $install_skipped"
    elif [ "$install_rc" -ne 0 ]; then
      echo "quickstart test: the install test failed (exit $install_rc)" >&2
      exit "$install_rc"
    fi
    # Sanitizer builds (only the test executables they run): unit tests under address+undefined,
    # the real-time core's tests under thread.
    configure_and_build build-asan tests_unit "-DSANITIZER=address;undefined" -DTT_BUILD_BENCH=OFF
    (cd build-asan && ctest --output-on-failure --no-tests=error -j "$jobs" -L unit)
    configure_and_build build-tsan tests_rt -DSANITIZER=thread -DTT_BUILD_BENCH=OFF
    (cd build-tsan && ctest --output-on-failure --no-tests=error -j "$jobs" -L rt)
    # The recording parsers under libFuzzer for 60 s (clang-14, its own build dir); a finding fails CI.
    FUZZ_BUILD_DIR="$here/build-fuzz" "$here/tests/fuzz/run.sh" 60
    echo "quickstart test: all suites passed in $(( $(date +%s) - start )) s${install_skipped:+ (WARNING: the install test did not run: $install_skipped)}${timing_skipped:+ (WARNING: timing tests SKIPPED, the host was outside their envelope: ${timing_skipped% }; build/timing-tests.log has the figures)}"
    ;;
  *)
    echo "usage: deploy/quickstart.sh [test]" >&2
    exit 2
    ;;
esac
