#!/bin/bash
# stereo_track_cli.sh TISSUETRACK WORKDIR
set -euo pipefail
tt=$1
work=$2
rm -rf "$work"
mkdir -p "$work"
frames=${TT_STEREO_FRAMES:-45}

"$tt" record --source sim-stereo:kidney --frames "$frames" --seed 1 --out "$work/rec" > "$work/record.log"
for f in stereo.yaml rgb.txt right.txt groundtruth.txt tool.txt tool.yaml truth/truth.yaml board.yaml; do
  [ -e "$work/rec/$f" ] || { echo "FAIL: the stereo recording has no $f"; exit 1; }
done
[ ! -e "$work/rec/depth.txt" ] || { echo "FAIL: a stereo recording has no depth.txt"; exit 1; }

"$tt" stereo-track --recording "$work/rec" --out "$work/out" | tee "$work/track.log"
python3 - "$work/out" "$frames" <<'PY'
import csv, json, sys
out, frames = sys.argv[1], int(sys.argv[2])
r = json.load(open(out + "/report.json"))
def check(ok, what):
    if not ok:
        print("FAIL:", what); sys.exit(1)
check(r["frames"] == frames, f"report frames {r['frames']}, expected {frames}")
check(r["frames_with_tool_mask"] == frames, "every frame has the kinematic tool mask")
e = r["error_mm"]["lattice_points"]
check(e["count"] > 100 * frames, f"lattice points evaluated against truth: {e['count']}")
print("lattice point error mm:", e, "tracked:", r["error_mm"]["tracked_points"], "solve ms:", r["solve_ms"]["total"])
check(e["p50"] < 1.0, f"median 3-D error of the lattice points {e['p50']:.2f} mm, expected < 1 mm")
check(e["mean"] < 2.0, f"mean 3-D error of the lattice points {e['mean']:.2f} mm, expected < 2 mm")
t = r["error_mm"]["tracked_points"]
check(t["p50"] < 1.5, f"median error of the tracked material points {t['p50']:.2f} mm, expected < 1.5 mm")
rows = list(csv.DictReader(open(out + "/frames.csv")))
check(len(rows) == frames, "one frames.csv row per frame")
for row in rows:
    check(float(row["stereo_det_j_min"]) > 0 and float(row["temporal_det_j_min"]) > 0, f"det J > 0 in frame {row['frame']}")
    check(int(row["stereo_iterations"]) > 0, f"LM iterations in frame {row['frame']}")
pts = list(csv.DictReader(open(out + "/points.csv")))
check(len(pts) == frames * r["lattice"]["knots_x"] * r["lattice"]["knots_y"], "one points.csv row per knot and frame")
PY

# A recording without stereo.yaml is refused, naming the file.
mkdir -p "$work/bad"
cp "$work/rec/rgb.txt" "$work/rec/right.txt" "$work/bad/"
if "$tt" stereo-track --recording "$work/bad" > "$work/bad.log" 2>&1; then
  echo "FAIL: stereo-track accepted a recording without stereo.yaml"; exit 1
fi
grep -q "stereo.yaml: missing" "$work/bad.log" || { echo "FAIL: the error does not name stereo.yaml:"; cat "$work/bad.log"; exit 1; }
echo "stereo_track_cli: OK"
