#!/usr/bin/env bash
# Records the shared simulated recordings (see CMakeLists.txt beside this file), two at a time.
#   record_sim.sh TISSUETRACK SOURCE_DIR OUT_ROOT NAME:SCENE:SEED:FRAMES...
# A recording is kept when its stamp (hash of the scene and everything it is made from, the seed,
# the frame count and the tissuetrack version) matches; otherwise it is recorded again.
set -euo pipefail
exe=$1 src=$2 out=$3
shift 3
mkdir -p "$out"

stamp_of() {  # scene seed frames
  local scene=$1 seed=$2 frames=$3
  {
    echo "scene=$scene seed=$seed frames=$frames"
    "$exe" --version
    cat "$src/config/scenes/$scene.yaml" "$src/config/board.yaml" "$src/config/camera.yaml" \
      "$src/config/materials.yaml" "$src/config/prepare.yaml" "$src/config/phantoms/$scene.off"
    # The code the recording comes from: simulator, recorder and file format, FEM and meshing.
    find "$src/drivers/sim" "$src/platform/recorder" "$src/platform/recording" "$src/components/fem/src" \
      "$src/components/fem/include" -type f \( -name '*.cpp' -o -name '*.hpp' \) -print0 | sort -z | xargs -0 cat
  } | sha256sum | cut -d' ' -f1
}

record_one() {  # name scene seed frames
  local name=$1 scene=$2 seed=$3 frames=$4
  local dir="$out/$name" stamp
  stamp=$(stamp_of "$scene" "$seed" "$frames")
  if [[ -f "$dir/.stamp" && "$(cat "$dir/.stamp")" == "$stamp" ]]; then
    echo "$name: up to date ($dir)"
    return 0
  fi
  rm -rf "$dir" "$dir.partial"
  local t0=$SECONDS
  if ! "$exe" record --source "sim:$scene" --frames "$frames" --seed "$seed" --out "$dir.partial" \
      > "$out/$name.log" 2>&1; then
    # A recording stopped by the source (e.g. the truth FEM became invalid under a deep press) is
    # still a valid, shorter recording; keep it when it has at least half the frames, and say so.
    local got=0
    [[ -f "$dir.partial/rgb.txt" ]] && got=$(grep -vc '^#' "$dir.partial/rgb.txt" || true)
    if (( got * 2 < frames )); then
      echo "$name: recording failed after $got of $frames frames:" >&2
      cat "$out/$name.log" >&2
      return 1
    fi
    echo "$name: WARNING: only $got of $frames frames: $(grep 'last source error' "$out/$name.log" || true)"
  fi
  mv "$dir.partial" "$dir"
  echo "$stamp" > "$dir/.stamp"
  echo "$name: recorded $frames frames of sim:$scene seed $seed in $((SECONDS - t0)) s ($(tail -n 1 "$out/$name.log"))"
}

pids=() names=() status=0
for spec in "$@"; do
  IFS=: read -r name scene seed frames <<< "$spec"
  record_one "$name" "$scene" "$seed" "$frames" &
  pids+=($!) names+=("$name")
  if (( ${#pids[@]} >= 2 )); then
    wait "${pids[0]}" || status=1
    pids=("${pids[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
exit $status
