#!/bin/sh
# Builds the libFuzzer targets with clang-14 (ASan + UBSan + fuzzer coverage) in build-fuzz/ and runs
# each for FUZZ_SECONDS (default 60) from the seed corpus. Exit status non-zero on any finding.
#   tests/fuzz/run.sh [seconds]
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
seconds=${1:-${FUZZ_SECONDS:-60}}
build=${FUZZ_BUILD_DIR:-$root/build-fuzz}
mkdir -p "$build"
CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DTT_BUILD_FUZZ=ON -DTT_BUILD_BENCH=OFF \
  "-DSANITIZER=address;undefined;fuzzer-no-link" > "$build/configure.log" 2>&1 ||
  { cat "$build/configure.log"; exit 1; }
ninja -C "$build" -j2 fuzz_recording_parsers
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$here"/corpus/* "$work"/
cd "$build/fuzz"
./fuzz_recording_parsers -max_total_time="$seconds" -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
  -print_final_stats=1 "$work"
