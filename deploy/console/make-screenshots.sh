#!/usr/bin/env bash
# Makes the console screenshots of docs/console.md: the console's own PNG frames (the same view as
# its window) next to the stand-in node of the DDS tests, one run per state, each on a domain of its
# own. Usage: deploy/console/make-screenshots.sh [BUILD_DIR] [OUT_DIR] [demo]
#   (defaults: build, docs/images/console). With `demo`, also the console next to the built-in demo
#   (`tissuetrack run`, the simulated kidney, its shipped label model): for each level it reaches
#   the frame of that level with the largest force (console_demo_<level>.png), the first STALE frame
#   after the node stopped (console_demo_stale.png), and the first UNKNOWN one if any. Screenshots of the real window under Xvfb:
#   TT_CONSOLE_SHOTS_DIR=docs/images/console ctest --test-dir build -R ConsoleWindow
set -euo pipefail

build=${1:-build}
out=${2:-docs/images/console}
node="$build/tests/integration/dds/tt_dds_test_node"
console="$build/bin/tissuetrack"
for exe in "$node" "$console"; do
  [ -x "$exe" ] || { echo "make-screenshots.sh: $exe not built (ninja -C $build tissuetrack tt_dds_test_node)" >&2; exit 1; }
done
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
unset CYCLONEDDS_URI

# shot NAME DOMAIN NODE_SECONDS CONSOLE_SECONDS NODE_OPTIONS...: the console's last frame of the run.
shot() {
  local name=$1 domain=$2 node_s=$3 console_s=$4
  shift 4
  cat > "$work/publish.yaml" <<YAML
publish:
  domain_id: $domain
  cyclonedds_config: $(realpath config/cyclonedds.xml)
  camera_image:
    enabled: true
    every_n_frames: 2
YAML
  "$node" --config "$work/publish.yaml" --duration "$node_s" --vertices 2500 --ready-file "$work/$name.ready" "$@" \
    > "$work/$name.node.log" 2>&1 &
  local pid=$!
  "$console" console --config "$work/publish.yaml" --no-window --size 1280x720 --duration "$console_s" \
    --out "$work/$name" > "$work/$name.console.log" 2>&1
  wait "$pid" || true
  local last
  last=$(ls "$work/$name"/frame_*.png | tail -n 1)
  cp "$last" "$out/console_$name.png"
  echo "make-screenshots.sh: $out/console_$name.png"
}

shot risk_free      141 5 4 --force 0.5
shot minimal_risk   142 5 4 --force 1.5
shot potential_risk 143 5 4 --force 2.5
shot risk           144 5 4 --force 3.5
shot unknown        145 5 4 --force 0.8 --unknown "no label model"
shot stale          146 2 5 --force 2.5

[ "${3:-}" = demo ] || exit 0
# The demo node (the simulated kidney, its shipped label model): the console's frames at 5 Hz with
# the level each showed (header of frame_NNNNN.tsv) and its force. Per level the demo reaches, the
# frame of that level with the largest force: console_demo_<level>.png; and the first frame after
# the node stopped, STALE with its last camera image still up: console_demo_stale.png.
# The node first, with SCHED_FIFO where the OS allows it (as in the operating room; without it a
# loaded machine starves the FEM and the presses are not labelled): a first demo run records the
# scene (minutes); the console starts once the node publishes, and stays 6 s after the node's 25 s
# for the STALE frame.
"$console" run --domain 147 --duration 25 --out "$work/demo-run" > "$work/demo.node.log" 2>&1 &
npid=$!
until grep -q "^dds: publishing" "$work/demo.node.log" 2>/dev/null; do
  kill -0 "$npid" 2>/dev/null || { echo "make-screenshots.sh: the demo node ended before publishing:" >&2; cat "$work/demo.node.log" >&2; exit 1; }
  sleep 0.2
done
"$console" console --domain 147 --no-window --size 1280x720 --duration 31 --png-hz 5 --out "$work/demo" \
  > "$work/demo.console.log" 2>&1
wait "$npid" || true
names=(unknown risk_free minimal_risk potential_risk risk)
best=("" "" "" "" "")
best_force=(0 -1 -1 -1 -1)
stale=""
shown_any=0
for tsv in "$work/demo"/frame_*.tsv; do
  header=$(head -n 1 "$tsv")
  level=$(sed -n 's/.*level \([0-4]\) banner.*/\1/p' <<< "$header")
  [ -n "$level" ] || continue
  if [ "$level" -gt 0 ]; then
    shown_any=1
    # The force text ("0.42 N") of the frame, 7th field of its `force` line.
    force=$(awk -F'\t' '$1 == "force" { sub(/ N$/, "", $7); print $7 }' "$tsv")
    if [[ "$force" =~ ^[0-9.]+$ ]] && awk -v a="$force" -v b="${best_force[$level]}" 'BEGIN { exit !(a > b) }'; then
      best_force[$level]=$force
      best[$level]=$tsv
    fi
  elif [ "$shown_any" = 1 ] && [ -z "$stale" ] && grep -q "banner STALE" <<< "$header" && grep -q "^camera	" "$tsv"; then
    stale=$tsv
  fi
  if [ "$level" = 0 ] && grep -q "banner LEVEL UNKNOWN" <<< "$header" && [ ! -e "$work/demo_unknown.png" ]; then
    cp "${tsv%.tsv}.png" "$work/demo_unknown.png"
    cp "${tsv%.tsv}.png" "$out/console_demo_unknown.png"
    echo "make-screenshots.sh: $out/console_demo_unknown.png"
  fi
done
[ "$shown_any" = 1 ] || { echo "make-screenshots.sh: the demo showed no level (see $work/demo.node.log)" >&2; exit 1; }
for level in 1 2 3 4; do
  if [ -n "${best[$level]}" ]; then
    cp "${best[$level]%.tsv}.png" "$out/console_demo_${names[$level]}.png"
    echo "make-screenshots.sh: $out/console_demo_${names[$level]}.png (${best_force[$level]} N)"
  else
    echo "make-screenshots.sh: the demo never showed ${names[$level]}"
  fi
done
if [ -n "$stale" ]; then
  cp "${stale%.tsv}.png" "$out/console_demo_stale.png"
  echo "make-screenshots.sh: $out/console_demo_stale.png"
else
  echo "make-screenshots.sh: no STALE frame with the camera image after the demo stopped" >&2
  exit 1
fi
