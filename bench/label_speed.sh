#!/usr/bin/env bash
# `make bench`, label speed in clutter: a clutter capture (seed 1004, the table layout) fused into
# a mesh of about 1M triangles (0.0065 m voxels), labelled with the capture's user boxes plus one drawn around all
# of them and the table, which covers a large part of every frame; `label` on every frame at
# 1920x1440 with all PNGs and CSVs written, with and without re-fusion. Writes
# bench-out/label_speed.md, which docs/benchmarks.md quotes.
set -euo pipefail
BIN=$(realpath "${1:-build/bin/scenelabel}")
OUT=${BENCH_OUT:-bench-out}
FRAMES=${BENCH_SPEED_FRAMES:-300}
VOXEL=${BENCH_SPEED_VOXEL:-0.0065}
mkdir -p "$OUT"
OUT=$(realpath "$OUT")
CAP="$OUT/capture-clutter-1004-$FRAMES"
DS="$OUT/dataset-label-speed"
if [ ! -f "$CAP/rgb.mp4" ]; then
  echo "bench: synthesising a $FRAMES-frame 1920x1440 clutter capture (once, a few minutes)"
  "$BIN" synth "$CAP" --preset clutter --seed 1004 --frames "$FRAMES" -q --force
fi
rm -rf "$DS"
"$BIN" import "$CAP" --out "$DS" -q
S="$DS/$(basename "$CAP")"
"$BIN" integrate "$S" --voxel-size "$VOXEL" -q

# The large box: one upright box around every annotated object and the furniture they stand on
# (as a user labelling the whole table with what is on it would draw), grown by 5 % per axis, as
# class "box": it covers a large part of most frames and nests every other box.
python3 - "$S" <<'PY'
import json, sys, os, itertools
scene = sys.argv[1]
ann = json.load(open(os.path.join(scene, "annotations.json")))
furniture = json.load(open(os.path.join(scene, "ground_truth", "distractors.json")))["bounding_boxes"]
def corners(b):
    q = b["orientation"]; w, x, y, z = q["w"], q["x"], q["y"], q["z"]
    r = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    for s in itertools.product((-0.5, 0.5), repeat=3):
        local = [s[i] * b["dimensions"][i] for i in range(3)]
        yield [b["position"][k] + sum(r[k][i] * local[i] for i in range(3)) for k in range(3)]
points = [p for b in ann["bounding_boxes"] + furniture for p in corners(b)]
lo = [min(p[k] for p in points) for k in range(3)]
hi = [max(p[k] for p in points) for k in range(3)]
meta = json.load(open(os.path.join(os.path.dirname(scene), "metadata.json")))
big = {"class_id": next(i["class_id"] for i in meta["instances"] if i["name"] == "box"),
       "instance_id": 1 + max(b["instance_id"] for b in ann["bounding_boxes"]),
       "dimensions": [1.05 * (hi[k] - lo[k]) for k in range(3)],
       "position": [(hi[k] + lo[k]) / 2 for k in range(3)],
       "orientation": {"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0}}
ann["bounding_boxes"].append(big)
tmp = os.path.join(scene, "annotations.json.tmp")
json.dump(ann, open(tmp, "w"), indent=2)
os.replace(tmp, os.path.join(scene, "annotations.json"))
print("large box %.2f x %.2f x %.2f m, %d boxes in all" % (*big["dimensions"], len(ann["bounding_boxes"])))
PY

REPORT="$S/labels/label_report.json"
get() { python3 -c "import json; r=json.load(open('$REPORT')); print($1)"; }
run() {  # name, label options... -> one table row
  local name=$1; shift
  /usr/bin/time -v -o "$OUT/label-speed.time" "$BIN" label "$S" -q "$@"
  local rss
  rss=$(awk '/Maximum resident/ {printf "%.0f", $6/1024}' "$OUT/label-speed.time")
  # How much of the frame the large box's label covers (its visible pixels in bbox_2d).
  local cover
  cover=$(python3 - "$S" <<'PY'
import csv, glob, json, os, sys
scene = sys.argv[1]
inst = json.load(open(os.path.join(scene, "labels", "instances.json")))["instances"]
index = max(i["annotation_index"] for i in inst)  # bbox_2d names instances by annotation index
fractions = []
for f in sorted(glob.glob(os.path.join(scene, "labels", "bbox_2d", "*.csv"))):
    px = 0
    for row in csv.DictReader(open(f)):
        if int(row["instance"]) == index: px = int(row["visible_pixels"])
    fractions.append(px)
print(" ".join(str(p) for p in fractions))
PY
)
  python3 - "$REPORT" "$name" "$rss" "$cover" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); name, rss = sys.argv[2], sys.argv[3]
px = [int(p) for p in sys.argv[4].split()]
frame = 1920 * 1440
mean = sum(px) / len(px) / frame
half = sum(p > frame / 2 for p in px) / len(px)
s = r["seconds"]
voxels = [v for v in r["geometry"].get("fine_voxel_size_m_per_box", []) if v > 0]
fine = "%.1f-%.1f mm" % (1000 * min(voxels), 1000 * max(voxels)) if voxels else "-"
print("| %s | %d | %s | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.0f %% (%.0f %% of frames over half) | %s |" % (
    name, r["triangles"], fine, s["frames_per_second"], s["labels"], s["geometry"],
    s["thread_seconds_label"], s.get("thread_seconds_colour", 0.0), s["thread_seconds_write"],
    100 * mean, 100 * half, rss))
PY
}
default=$(run "default (surface ownership, re-fused at 3 mm, colour snap)")
nosnap=$(run "\`--colour-snap 0\` (no colour frame read)" --colour-snap 0)
coarse=$(run "\`--no-refine --colour-snap 0\`" --no-refine --colour-snap 0)
cpu=$(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')
{
  echo "### Label speed in clutter ($(date -u +%Y-%m-%d), $(nproc) cores, $cpu)"
  echo
  echo "\`scenelabel synth --preset clutter --seed 1004 --frames $FRAMES\` (table layout, 1920x1440), imported,"
  echo "integrated at $VOXEL m voxels, labelled on every frame with its user boxes plus one upright box around"
  echo "all of them and the table (grown 5 %), writing every PNG and CSV. Frames/s counts the per-frame stage; the"
  echo "geometry (support surfaces, ownership, re-fusion) runs once before it. Thread seconds: rendering"
  echo "and deriving the labels, reading the colour frame (a JPEG decode) and snapping the outlines to it,"
  echo "and encoding and writing the files, summed over threads."
  echo
  echo "Scene mesh: $(python3 -c "import json; print(json.load(open('$S/scene/integrate_report.json'))['mesh']['triangles'])") triangles."
  echo
  echo "| labels | label mesh triangles | re-fusion voxels | frames/s | frames wall s | geometry s | render thread s | colour thread s | write thread s | large box's share of the frame (mean) | peak RSS MB |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|"
  echo "$default"
  echo "$nosnap"
  echo "$coarse"
  echo
  echo "Target: >= 30 frames/s (issue 11, section 5)."
} | tee "$OUT/label_speed.md"
