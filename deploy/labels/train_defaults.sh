#!/usr/bin/env bash
# Makes the shipped label models config/labels/{sponge,kidney,brain}.yaml and prints their scores on
# held-out recordings.
#
#   deploy/labels/train_defaults.sh [BUILD_DIR]      (default build/)
#
# For each phantom it records simulated training and held-out recordings with truth/ (other seeds,
# so other noise, press positions, depths and speeds as the scene randomises them), trains with the
# default options (docs/decisions/0501) and evaluates on the held-out set. Same build, same
# command, same files: the simulator and the EM initialisation are seeded and the model file holds
# no date.
#
# The tracker's model of each phantom is prepared from config/phantoms/TISSUE.off with
# config/prepare.yaml, as the simulator prepares it (`labels train` does this itself). Recording
# runs the whole truth FEM per frame and is the slow part: recordings run TT_LABELS_JOBS at a time
# (default 2), and recordings already made (a complete truth/ present) are reused.
#
# Environment: TT_LABELS_TISSUES (default "sponge kidney brain"), TT_LABELS_TRAIN_SEEDS (default
# "11 12 13"), TT_LABELS_HELDOUT_SEEDS ("101 102"), TT_LABELS_FRAMES (frames per recording, default
# the whole scene), TT_LABELS_WORK (default BUILD_DIR/labels-training), TT_LABELS_FROM_FRAMES=1
# (train and evaluate from the frames tables a previous run kept in TT_LABELS_WORK/frames, without
# tracking again: for comparing options; the tables must come from the current tracker).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${1:-$here/build}
tt=$build/bin/tissuetrack
work=${TT_LABELS_WORK:-$build/labels-training}
jobs=${TT_LABELS_JOBS:-2}
read -r -a tissues <<< "${TT_LABELS_TISSUES:-sponge kidney brain}"
read -r -a train_seeds <<< "${TT_LABELS_TRAIN_SEEDS:-11 12 13}"
read -r -a heldout_seeds <<< "${TT_LABELS_HELDOUT_SEEDS:-101 102}"
frame_args=()
[ -n "${TT_LABELS_FRAMES:-}" ] && frame_args=(--frames "$TT_LABELS_FRAMES")
[ -x "$tt" ] || { echo "train_defaults: $tt not found (build first)" >&2; exit 2; }

mkdir -p "$work"
# One recording; a recording is complete when `record` succeeded (it writes .complete last).
record() {
  local tissue=$1 seed=$2 dir=$3
  [ -f "$dir/.complete" ] && return 0
  rm -rf "$dir"
  if "$tt" record --source "sim:$tissue" "${frame_args[@]}" --seed "$seed" --out "$dir" > "$dir.log" 2>&1; then
    touch "$dir/.complete"
  else
    echo "train_defaults: recording sim:$tissue seed $seed failed, see $dir.log" >&2
    return 1
  fi
}

pending=()
for tissue in "${tissues[@]}"; do
  for s in "${train_seeds[@]}"; do pending+=("$tissue $s $work/$tissue-train-$s"); done
  for s in "${heldout_seeds[@]}"; do pending+=("$tissue $s $work/$tissue-heldout-$s"); done
done
echo "recording ${#pending[@]} simulated recordings into $work, $jobs at a time ..."
pids=()
failed=0
for p in "${pending[@]}"; do
  read -r tissue seed dir <<< "$p"
  record "$tissue" "$seed" "$dir" &
  pids+=($!)
  if [ "${#pids[@]}" -ge "$jobs" ]; then
    wait "${pids[0]}" || failed=1
    pids=("${pids[@]:1}")
  fi
done
for pid in "${pids[@]}"; do wait "$pid" || failed=1; done
[ "$failed" -eq 0 ] || exit 1

for tissue in "${tissues[@]}"; do
  train=() heldout=()
  for s in "${train_seeds[@]}"; do train+=("$work/$tissue-train-$s"); done
  for s in "${heldout_seeds[@]}"; do heldout+=("$work/$tissue-heldout-$s"); done
  if [ "${TT_LABELS_FROM_FRAMES:-0}" = 1 ]; then
    train_frames=() heldout_frames=()
    for d in "${train[@]}"; do train_frames+=("$work/frames/$(basename "$d").csv"); done
    for d in "${heldout[@]}"; do heldout_frames+=("$work/frames/$(basename "$d").csv"); done
    "$tt" labels train --tissue "$tissue" --frames "${train_frames[@]}" --out "$here/config/labels/$tissue.yaml" \
      | tee "$work/$tissue-training.txt"
    "$tt" labels evaluate --model "$here/config/labels/$tissue.yaml" --tissue "$tissue" --frames "${heldout_frames[@]}" \
      | tee "$work/$tissue-heldout-evaluation.txt"
    continue
  fi
  # The tracked frames tables are kept (frames/), so other features or K can be compared with
  # `labels train|evaluate --frames` without tracking again.
  "$tt" labels train --tissue "$tissue" --recordings "${train[@]}" --out "$here/config/labels/$tissue.yaml" \
    --export-frames "$work/frames" | tee "$work/$tissue-training.txt"
  "$tt" labels evaluate --model "$here/config/labels/$tissue.yaml" --tissue "$tissue" --recordings "${heldout[@]}" \
    --export-frames "$work/frames" | tee "$work/$tissue-heldout-evaluation.txt"
done
