#!/usr/bin/env bash
# The scene-geometry pilot of docs/results.md ("Scene variants"): UR5, guided and RS, the first
# 20 benchmark objects x 10 grasps, in S1 / S2 and in wider or shorter variants of them, or in B
# and variants with the objects farther out and smaller stands (bench/scene_variants/*.yaml),
# then one table. About 80 s per scene on one core; resumable (per-object files under
# $OUT/work_<scene>). Usage: bench/scene_variants.sh [scene names... | b-pilot]
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-.cache/scene_variants}
OBJECTS=${OBJECTS:-20}
mkdir -p "$OUT"
scenes=("$@")
if [ "${scenes[*]:-}" = b-pilot ]; then
  scenes=(b b_x89 b_x93 b_s08 b_x89s08 b_x93s08 b_x97s08 b_x100s08 b_s06 b_x93s06 b_x97s06 b_table b_table_x89)
elif [ ${#scenes[@]} -eq 0 ]; then
  scenes=(s1 s1_w20 s1_w22 s1_w24 s1_x45 s1_w20x45 s1_w22x45 s1_w24x45 s2 s2_side30 s2_back80 s2_both s2_s30b84 s2_s34b80)
fi
for v in "${scenes[@]}"; do
  scene=$v
  [ -f "bench/scene_variants/$v.yaml" ] && scene=bench/scene_variants/$v.yaml
  python -m armaware_ros.evaluation.benchmark --arm ur5 --scene "$scene" --methods guided,rs \
    --objects "$OBJECTS" --grasps-per-object 10 --seed 0 --dataset data/benchmark_objects --workers 1 --threads 1 \
    --work "$OUT/work_$v" --out "$OUT/bench_$v.json" --no-plot
done
python - "$OUT" "${scenes[@]}" <<'PY'
import json, sys
out, scenes = sys.argv[1], sys.argv[2:]
keys = ("CFR", "RFR", "FR", "GSR", "SR", "OSR")
print("| scene | guided " + " / ".join(keys) + " | RS " + " / ".join(keys) + " | RFR guided / RS | FR guided / RS |")
print("|---|---|---|---|---|")
for v in scenes:
    m = json.load(open(f"{out}/bench_{v}.json"))["methods"]
    g, r = m["guided"], m["rs"]
    print(f"| {v} | " + " / ".join(f"{g[k]:.1f}" for k in keys) + " | " + " / ".join(f"{r[k]:.1f}" for k in keys)
          + f" | {g['RFR'] / max(r['RFR'], 1e-9):.2f}x | {g['FR'] / max(r['FR'], 1e-9):.2f}x |")
PY
