#!/usr/bin/env bash
# Makes the shipped label models config/labels/{sponge,kidney,brain}.yaml and prints their scores on
# held-out recordings.
#
#   deploy/labels/train_defaults.sh [BUILD_DIR]      (default build/)
#
# For each phantom it records simulated training and held-out recordings with truth/ (other seeds,
# so other noise, press positions, depths and speeds as the scene randomises them), trains with the
# default options (docs/decisions/0501) and evaluates on the held-out set. Same build, same
# command, same files: the EM initialisation is seeded and the model file holds no date.
#
# The tracker's model of each phantom is prepared from config/phantoms/TISSUE.off with
# config/prepare.yaml, as the simulator prepares it (`labels train` does this itself). Recording
# runs the whole truth FEM per frame and is the slow part; recordings already made (truth/ present)
# are reused. TT_LABELS_FRAMES limits the frames per recording (default: the whole scene).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${1:-$here/build}
tt=$build/bin/tissuetrack
work=${TT_LABELS_WORK:-$build/labels-training}
train_seeds=(11 12 13)
heldout_seeds=(101 102)
frame_args=()
[ -n "${TT_LABELS_FRAMES:-}" ] && frame_args=(--frames "$TT_LABELS_FRAMES")

mkdir -p "$work"
for tissue in sponge kidney brain; do
  train=() heldout=()
  for s in "${train_seeds[@]}"; do
    d=$work/$tissue-train-$s
    [ -d "$d/truth" ] || "$tt" record --source "sim:$tissue" "${frame_args[@]}" --seed "$s" --out "$d"
    train+=("$d")
  done
  for s in "${heldout_seeds[@]}"; do
    d=$work/$tissue-heldout-$s
    [ -d "$d/truth" ] || "$tt" record --source "sim:$tissue" "${frame_args[@]}" --seed "$s" --out "$d"
    heldout+=("$d")
  done
  "$tt" labels train --tissue "$tissue" --recordings "${train[@]}" --out "$here/config/labels/$tissue.yaml"
  "$tt" labels evaluate --model "$here/config/labels/$tissue.yaml" --tissue "$tissue" --recordings "${heldout[@]}" \
    | tee "$work/$tissue-heldout-evaluation.txt"
done
