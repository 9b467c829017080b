#!/usr/bin/env bash
# `make bench`, the studio's efficiency (issue 12, acceptance 3): user actions per object, scripted
# through the real window under Xvfb with xdotool. Per scene of the clutter benchmark (its
# true-pose scenes, bench/label_accuracy.sh):
#   1. a copy with no boxes; `scenelabel propose`;
#   2. bench/studio_eyes plans the user's actions from the ground truth (it plays the eyes);
#   3. `scenelabel studio` under Xvfb gets them as X events (xdotool), ending with Ctrl+S, Ctrl+Q;
#      the saved boxes must be those the plan expects;
#   4. `label` with the user's boxes and, on a second copy, with the true boxes; `eval labels`
#      per object: an object is done when its mean mask IoU is within 0.02 of the true boxes'.
#   5. objects still off: up to two more rounds, the user (the eyes again) selecting each such box
#      and pushing its faces towards the object (Alt+drag), saving, labelling again.
# Every key press, click and drag counts as one action (Ctrl+S and Ctrl+Q included, each round).
#
#   bench/studio_efficiency.sh [scenelabel] [dev|test]
# Seeds: dev 1000-1002 (tune the eyes on these), test 2000-2002 (report). Env: BENCH_OUT
# (bench-out), BENCH_EFFICIENCY_GOOD (the owned-surface IoU the eyes want, 0.9), BENCH_CLUTTER_EVERY
# (2), BENCH_EFFICIENCY_SEEDS (overrides the seeds). Writes $BENCH_OUT/efficiency/<set>.md.
set -euo pipefail
BIN=$(realpath "${1:-build/bin/scenelabel}")
SET=${2:-test}
EYES=$(dirname "$BIN")/studio_eyes
OUT=$(realpath "${BENCH_OUT:-bench-out}")
EVERY=${BENCH_CLUTTER_EVERY:-2}
GOOD=${BENCH_EFFICIENCY_GOOD:-0.9}
case "$SET" in
  dev) SEEDS="1000 1001 1002" ;;
  test) SEEDS="2000 2001 2002" ;;
  *) echo "bench/studio_efficiency.sh: expected dev or test, got '$SET'" >&2; exit 2 ;;
esac
SEEDS=${BENCH_EFFICIENCY_SEEDS:-$SEEDS}
WORK="$OUT/efficiency"
mkdir -p "$WORK"

# A copy of a true-pose scene (frames hard-linked, scene/ copied) with `annotations.json`.
copy_scene() {  # src dst annotations-json
  local src=$1 dst=$2
  rm -rf "$(dirname "$dst")"
  mkdir -p "$(dirname "$dst")"
  cp "$(dirname "$src")/metadata.json" "$(dirname "$dst")/metadata.json"
  cp -al "$src" "$dst"
  rm -rf "$dst/labels" "$dst/scene" "$dst"/annotations.json*
  cp -a "$src/scene" "$dst/scene"
  cp "$3" "$dst/annotations.json"
}

# Plays actions.txt into the studio window; prints the seconds from the window's first frame to
# its exit.
drive() {  # scene actions
  SCENE=$1 ACTIONS=$2 BIN=$BIN xvfb-run -a -s "-screen 0 1280x800x24" bash -c '
    set -euo pipefail
    "$BIN" studio "$SCENE" --size 1280 --log-status 2> "$SCENE/../studio.log" &
    PID=$!
    WID=$(timeout 60 xdotool search --sync --name "scenelabel studio")
    WID=${WID%%$'"'"'\n'"'"'*}
    sleep 3
    xdotool windowfocus --sync "$WID" 2>/dev/null || true
    start=$(date +%s.%N)
    while read -r what a b c d; do
      case "$what" in
        key) xdotool key --clearmodifiers "$a"; sleep 0.3 ;;
        click) xdotool mousemove --window "$WID" "$a" "$b"; sleep 0.1; xdotool click 1; sleep 0.5 ;;
        shiftclick)
          xdotool mousemove --window "$WID" "$a" "$b"; sleep 0.1
          xdotool keydown shift click 1 keyup shift; sleep 1 ;;
        drag)
          xdotool mousemove --window "$WID" "$a" "$b"; sleep 0.1
          xdotool mousedown 1; sleep 0.1
          xdotool mousemove --window "$WID" "$c" "$d"; sleep 0.1
          xdotool mouseup 1; sleep 0.3 ;;
        altdrag)
          xdotool mousemove --window "$WID" "$a" "$b"; sleep 0.1
          xdotool keydown alt mousedown 1; sleep 0.1
          xdotool mousemove --window "$WID" "$c" "$d"; sleep 0.1
          xdotool mouseup 1 keyup alt; sleep 0.3 ;;
        ctrldrag)
          xdotool mousemove --window "$WID" "$a" "$b"; sleep 0.1
          xdotool keydown ctrl mousedown 1; sleep 0.1
          xdotool mousemove --window "$WID" "$c" "$d"; sleep 0.1
          xdotool mouseup 1 keyup ctrl; sleep 0.3 ;;
        *) echo "unknown action $what" >&2; exit 1 ;;
      esac
    done < "$ACTIONS"
    for i in $(seq 100); do kill -0 $PID 2>/dev/null || break; sleep 0.2; done
    if kill -0 $PID 2>/dev/null; then echo "studio did not quit" >&2; kill $PID; exit 1; fi
    wait $PID
    echo "$start $(date +%s.%N)" | awk "{printf \"%.1f\n\", \$2 - \$1}"
  '
}

for seed in $SEEDS; do
  src="$OUT/clutter/s$seed/true/capture"
  dir="$WORK/s$seed"
  if [ ! -f "$src/scene/integrated.ply" ]; then
    echo "bench/studio_efficiency.sh: no $src: run bench/label_accuracy.sh $SET first" >&2
    exit 1
  fi
  mkdir -p "$dir"
  echo '{"bounding_boxes": [], "keypoints": [], "rectangles": []}' > "$dir/empty.json"
  copy_scene "$src" "$dir/user/capture" "$dir/empty.json"
  copy_scene "$src" "$dir/truth/capture" "$src/ground_truth/boxes.json"
  "$BIN" propose "$dir/user/capture" -q
  "$BIN" label "$dir/truth/capture" --every "$EVERY" -q
  "$BIN" eval labels "$dir/truth/capture" --json > "$dir/truth.json"
  # Round 1: the proposals and the fits. Later rounds (at most two): the user has seen the labels
  # of some objects come out off and pushes their boxes' faces.
  rm -f "$dir"/actions-*.txt "$dir"/expected-*.json "$dir"/user-*.json
  fix=""
  session_s=0
  for round in 1 2 3; do
    "$EYES" "$dir/user/capture" "$dir/actions-$round.txt" "$dir/expected-$round.json" \
      --good "$GOOD" ${fix:+--fix "$fix"} > "$dir/plan-$round.txt" 2> "$dir/eyes-$round.log"
    if [ ! -s "$dir/actions-$round.txt" ]; then  # the eyes see nothing more to do
      rm -f "$dir/actions-$round.txt" "$dir/expected-$round.json"
      break
    fi
    s=$(drive "$dir/user/capture" "$dir/actions-$round.txt")
    session_s=$(echo "$session_s $s" | awk '{print $1 + $2}')
    "$BIN" label "$dir/user/capture" --every "$EVERY" -q
    "$BIN" eval labels "$dir/user/capture" --json > "$dir/user-$round.json"
    fix=$(python3 - "$dir/user-$round.json" "$dir/truth.json" <<'PY'
import json, sys
user = {o["gt_value"]: o["mask_iou_mean"] for o in json.load(open(sys.argv[1]))["objects"]}
truth = {o["gt_value"]: o["mask_iou_mean"] for o in json.load(open(sys.argv[2]))["objects"]}
print(",".join(str(g - 1) for g, t in sorted(truth.items()) if user.get(g, 0.0) < t - 0.02))
PY
)
    [ -n "$fix" ] || break
  done
  echo "{\"session_s\": $session_s}" > "$dir/seconds.json"
done

python3 - "$WORK" "$SET" "$SEEDS" <<'PY' | tee "$WORK/$SET.md"
import json, os, sys
def truth_objects(d):
    return {o["gt_value"]: o for o in json.load(open(f"{d}/truth.json"))["objects"]}
work, name, seeds = sys.argv[1], sys.argv[2], sys.argv[3].split()
# Keystroke-level model (Card, Moran and Newell 1980): a key 0.28 s (average typist), pointing
# and clicking 1.1 + 0.2 s, a drag 1.1 + 0.2 + 1.1 s, and 1.35 s to decide, once per object.
KLM = {"key": 0.28, "click": 1.3, "shiftclick": 1.3 + 0.28, "drag": 2.4, "altdrag": 2.4 + 0.28, "ctrldrag": 2.4 + 0.28}
rows, totals = [], {"objects": 0, "actions": 0, "done": 0, "klm": 0.0, "session": 0.0}
names = {}
for seed in seeds:
    d = f"{work}/s{seed}"
    rounds = sorted(int(f[8:-4]) for f in os.listdir(d) if f.startswith("actions-"))
    actions = [l.split()[0] for r in rounds for l in open(f"{d}/actions-{r}.txt") if l.strip()]
    expected = json.load(open(f"{d}/expected-{rounds[-1]}.json"))["bounding_boxes"]
    saved = json.load(open(f"{d}/user/capture/annotations.json"))["bounding_boxes"]
    same = len(saved) == len(expected) and all(
        a["class_id"] == b["class_id"] and
        max(abs(x - y) for x, y in zip(a["position"] + a["dimensions"], b["position"] + b["dimensions"])) < 1e-4
        for a, b in zip(saved, expected))
    user = {o["gt_value"]: o for o in json.load(open(f"{d}/user-{rounds[-1]}.json"))["objects"]}
    first = {o["gt_value"]: o for o in json.load(open(f"{d}/user-1.json"))["objects"]}
    done_first = sum(1 for g, t in truth_objects(d).items()
                     if first.get(g, {"mask_iou_mean": 0})["mask_iou_mean"] >= t["mask_iou_mean"] - 0.02)
    truth = {o["gt_value"]: o for o in json.load(open(f"{d}/truth.json"))["objects"]}
    for c in json.load(open(f"{d}/truth.json"))["classes"]:
        names[c["class_id"]] = c["name"]
    per = []
    for g, t in sorted(truth.items()):
        u = user.get(g, {"mask_iou_mean": 0.0})
        per.append((t["class_id"], u["mask_iou_mean"], t["mask_iou_mean"]))
    done = sum(1 for _, u, t in per if u >= t - 0.02)
    secs = json.load(open(f"{d}/seconds.json"))
    klm = sum(KLM[a] for a in actions) + 1.35 * len(per)
    kinds = {k: actions.count(k) for k in ("key", "click", "shiftclick", "drag", "altdrag", "ctrldrag")}
    kinds["drag"] += kinds.pop("altdrag") + kinds.pop("ctrldrag")
    strategy = open(f"{d}/plan-1.txt").read().split()[1] + f", {len(rounds)} round(s), {done_first} done after the first"
    rows.append((seed, len(per), len(actions), kinds, done, klm, secs, same, strategy, per))
    totals["objects"] += len(per); totals["actions"] += len(actions); totals["done"] += done
    totals["klm"] += klm; totals["session"] += secs["session_s"]
print(f"Studio efficiency, {name} seeds {', '.join(seeds)} (clutter benchmark, true poses), "
      f"window 1280x800 under Xvfb, real X events (xdotool):")
print()
print("| seed | objects | actions | keys / clicks / Shift+clicks / drags | per object | objects within 0.02 of the true boxes' mask IoU | KLM s per object | scripted session s per object | saved = planned | proposals, rounds |")
print("|---|---|---|---|---|---|---|---|---|---|")
for seed, n, a, k, done, klm, secs, same, strategy, per in rows:
    print(f"| {seed} | {n} | {a} | {k['key']} / {k['click']} / {k['shiftclick']} / {k['drag']} | "
          f"{a / n:.2f} | {done} of {n} | {klm / n:.1f} | {secs['session_s'] / n:.1f} | "
          f"{'yes' if same else 'NO'} | {strategy} |")
n = totals["objects"]
print(f"| **all** | {n} | {totals['actions']} | | **{totals['actions'] / n:.2f}** | {totals['done']} of {n} | "
      f"{totals['klm'] / n:.1f} | {totals['session'] / n:.1f} | | |")
print()
print("Per object, mask IoU against the ground truth with the user's boxes / with the true boxes:")
print()
for seed, n, a, k, done, klm, secs, same, strategy, per in rows:
    print(f"- {seed}: " + ", ".join(
        f"{names.get(c, c)} {u:.3f} / {t:.3f}{'' if u >= t - 0.02 else ' (off)'}" for c, u, t in per))
PY
