#!/bin/bash
# stereo_track_cli.sh TISSUETRACK WORKDIR CONFIG_DIR
set -euo pipefail
tt=$1
work=$2
config=$3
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
check(r["det_j_min"]["stereo"] > 0 and r["det_j_min"]["temporal"] > 0, f"det J > 0 in every frame: {r['det_j_min']}")
check(r["lm_iterations_median"]["stereo"] <= 20 and r["lm_iterations_median"]["temporal"] <= 20,
      f"median LM iterations at most 20: {r['lm_iterations_median']}")
rm = r["tracked_points_rmse_mm"]
check(rm["count"] == t["count"] and all(0 < rm[k] < 3.0 for k in "xyz"), f"per-axis RMSE of the tracked points: {rm}")
dm = r["tracked_displacement_rmse_mm"]
print("tracked points RMSE mm:", rm, "their displacement:", dm)
check(r["temporal_images"]["photometric"] == "local", f"the temporal warp's default images: {r['temporal_images']}")
# The accuracy target, 0.5 mm per axis (0.38 / 0.49 / 0.66 mm on these frames before points on steep
# surfaces were left out).
check(dm["count"] == t["count"] and all(0 < dm[k] < 0.5 for k in "xyz"), f"per-axis displacement RMSE: {dm}")
st = r["steep"]
knots = r["lattice"]["knots_x"] * r["lattice"]["knots_y"]
check(st["max_inclination_deg"] == 70 and 0 < st["lattice_points"] < 0.35 * frames * knots,
      f"lattice points left out on steep surfaces are counted, and are a minority: {st}")
rows = list(csv.DictReader(open(out + "/frames.csv")))
check(len(rows) == frames, "one frames.csv row per frame")
for row in rows:
    check(float(row["stereo_det_j_min"]) > 0 and float(row["temporal_det_j_min"]) > 0, f"det J > 0 in frame {row['frame']}")
    check(int(row["stereo_iterations"]) > 0, f"LM iterations in frame {row['frame']}")
    check(int(row["valid_points"]) + int(row["steep_points"]) <= knots, f"valid and steep points in frame {row['frame']}")
    for w in ("stereo", "temporal"):
        check(int(row[w + "_full_evaluations"]) >= 1 and int(row[w + "_factorizations"]) >= int(row[w + "_iterations"]) - 1,
              f"the {w} solve's cost is counted in frame {row['frame']}")
# The contact point (seed 001's Fig. 8): the first press starts within these frames.
c = r["contact_point"]
crows = list(csv.DictReader(open(out + "/contact.csv")))
print("contact point:", c)
check(c["presses"] >= 1 and c["frames"] == len(crows) and len(crows) >= 10, f"frames in contact evaluated: {c}")
check(all(0 <= c["rmse_mm"][k] < 10.0 for k in "xyz"), f"contact point RMSE: {c['rmse_mm']}")
# The estimate follows the press: along the axis the tool moves most, it correlates with the tool.
axis = max("xyz", key=lambda k: max(abs(float(row["tool_d" + k + "_mm"])) for row in crows))
tool = [float(row["tool_d" + axis + "_mm"]) for row in crows]
est = [float(row["d" + axis + "_mm"]) for row in crows]
mt, me = sum(tool) / len(tool), sum(est) / len(est)
cov = sum((a - mt) * (b - me) for a, b in zip(tool, est))
corr = cov / max(1e-12, (sum((a - mt) ** 2 for a in tool) * sum((b - me) ** 2 for b in est)) ** 0.5)
check(corr > 0.5, f"the contact point's estimate follows the tool along {axis}: correlation {corr:.2f}")
pts = list(csv.DictReader(open(out + "/points.csv")))
check(len(pts) == frames * r["lattice"]["knots_x"] * r["lattice"]["knots_y"], "one points.csv row per knot and frame")
PY

# The stereo depth drives the FEM tracker: the node (--fast) and `track` on the stereo recording.
# The endoscope sees no marker board: the camera pose is its kinematic pose (groundtruth.txt).
cp -r "$config" "$work/cfg"
sed -i 's/^  source: markers /  source: groundtruth /' "$work/cfg/vision.yaml"
grep -q "^  source: groundtruth " "$work/cfg/vision.yaml" || { echo "FAIL: could not set pose.source in vision.yaml"; exit 1; }
"$tt" run --config "$work/cfg/node.yaml" --source "stereo-replay:$work/rec" --fast --no-dds --out "$work/node" > "$work/node.log"
model="${XDG_CACHE_HOME:-$HOME/.cache}/tissuetrack/models/kidney.ttm"
"$tt" track --model "$model" --recording "$work/rec" --config "$work/cfg/vision.yaml" --vtu-every 0 --out "$work/track" > "$work/track_fem.log"
python3 - "$work" "$frames" <<'PY'
import json, sys
work, frames = sys.argv[1], int(sys.argv[2])
def check(ok, what):
    if not ok:
        print("FAIL:", what); sys.exit(1)
r = json.load(open(work + "/node/report.json"))
a = r["accuracy"]
print("node on stereo depth:", {k: a.get(k) for k in ("frames", "mean_vertex_error_mm", "max_vertex_error_mm", "force_rms_n", "peak_true_force_n")},
      "trusted", r["force"]["trusted"])
check(r["frames"]["processed"] == frames, f"node processed {r['frames']['processed']} of {frames} frames")
check(r["force"]["trusted"] == frames, f"a trusted force on {r['force']['trusted']} of {frames} frames")
check(a["frames"] == frames, "every frame evaluated against truth")
check(a["mean_vertex_error_mm"] < 0.5, f"mean vertex error {a['mean_vertex_error_mm']:.3f} mm, expected < 0.5 mm")
check(a["max_vertex_error_mm"] < 5.0, f"max vertex error {a['max_vertex_error_mm']:.3f} mm, expected < 5 mm")
t = json.load(open(work + "/track/errors.json"))
rec = t["recordings"][0]
v = rec["vertex_error"]
print("track on stereo depth: tracked", rec["tracked"], "of", rec["frames"], "vertex error mm", v)
check(rec["frames"] == frames and rec["tracked"] == frames, f"track tracked {rec['tracked']} of {rec['frames']} frames")
check(rec["pose_valid"] == frames, "a camera pose on every frame")
check(v["mean"] < 0.5, f"track's mean vertex error {v['mean']:.3f} mm, expected < 0.5 mm")
check(abs(v["mean"] - a["mean_vertex_error_mm"]) <= 0.1 * max(v["mean"], a["mean_vertex_error_mm"]),
      f"track ({v['mean']:.4f} mm) and the node ({a['mean_vertex_error_mm']:.4f} mm) within 10 %")
PY
# A stereo source is refused in live mode, saying why and what to use.
if "$tt" run --source "stereo-replay:$work/rec" --no-dds --duration 1 > "$work/live.log" 2>&1; then
  echo "FAIL: the node ran a stereo source in live mode"; exit 1
fi
grep -q "with --fast only" "$work/live.log" || { echo "FAIL: the live refusal does not say why:"; cat "$work/live.log"; exit 1; }

# A recording without stereo.yaml is refused, naming the file.
mkdir -p "$work/bad"
cp "$work/rec/rgb.txt" "$work/rec/right.txt" "$work/bad/"
if "$tt" stereo-track --recording "$work/bad" > "$work/bad.log" 2>&1; then
  echo "FAIL: stereo-track accepted a recording without stereo.yaml"; exit 1
fi
grep -q "stereo.yaml: missing" "$work/bad.log" || { echo "FAIL: the error does not name stereo.yaml:"; cat "$work/bad.log"; exit 1; }
echo "stereo_track_cli: OK"
