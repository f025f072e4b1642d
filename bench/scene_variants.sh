#!/usr/bin/env bash
# The scene-geometry pilot of docs/results.md ("Scene variants"): UR5, guided and RS, the first
# 20 benchmark objects x 10 grasps, in S1 / S2 and in wider or shorter variants of them, or in B
# and variants with the objects farther out and smaller stands (bench/scene_variants/*.yaml),
# then one table. About 80 s per scene on one core; resumable (per-object files under
# $OUT/work_<arm>_<scene>). Usage: bench/scene_variants.sh [scene names... | b-pilot | s4-pilot]
# Run from the venv (python on PATH: PATH=.venv/bin:$PATH).
#
# s4-pilot (thirty-fifth session, docs/results.md "S4 calibration"): the Panda's RS alone, without
# the execution check, the first 40 objects, in S4 as it was until the thirty-fourth session
# (s4_until_s34) and variants with a lower board, the objects nearer the robot or higher, with and
# without the board: where does RS's FR fall in the issue's 10-35 % band? (s4_nearer_h24 is the S4
# of config/scenes since.) ARM, METHODS, OBJECTS and NO_GSR (1: --no-gsr) override what a preset sets.
#
# s1-panda-pilot (thirty-sixth session, docs/results.md "Panda S1 calibration"): the same, for the Panda
# in S1, whose RS reached 3.45 % FR there, below the band: S1's corridor unchanged, the stand and the
# objects nearer the robot (x = 0.56 / 0.52 / 0.48 / 0.44 instead of 0.60). On 40 objects x = 0.52 came
# nearest the paper's Franka S1 (10.58 %), on all 220 (OBJECTS=220 OUT=.cache/scene_variants_220) x = 0.48,
# which is the Panda's S1 since (config/scenes/s1_corridor_panda.yaml).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-.cache/scene_variants}
scenes=("$@")
if [ "${scenes[*]:-}" = s4-pilot ]; then
  scenes=(s4_until_s34 s4_noboard s4_h24 s4_h20 s4_near s4_near_noboard s4_near_h24 s4_near_h22 s4_near_h20 s4_nearer_h24 s4_tall
          s4_tall_noboard)
  ARM=${ARM:-panda} METHODS=${METHODS:-rs} OBJECTS=${OBJECTS:-40} NO_GSR=${NO_GSR:-1} WORKERS=${WORKERS:-2}
elif [ "${scenes[*]:-}" = s1-panda-pilot ]; then
  scenes=(s1_corridor s1_panda_x56 s1_panda_x52 s1_panda_x48 s1_panda_x44)
  ARM=${ARM:-panda} METHODS=${METHODS:-rs} OBJECTS=${OBJECTS:-40} NO_GSR=${NO_GSR:-1} WORKERS=${WORKERS:-2}
fi
ARM=${ARM:-ur5}
METHODS=${METHODS:-guided,rs}
OBJECTS=${OBJECTS:-20}
WORKERS=${WORKERS:-1}
gsr=()
[ "${NO_GSR:-0}" = 1 ] && gsr=(--no-gsr)
mkdir -p "$OUT"
if [ "${scenes[*]:-}" = b-pilot ]; then
  scenes=(b b_x89 b_x93 b_s08 b_x89s08 b_x93s08 b_x97s08 b_x100s08 b_s06 b_x93s06 b_x97s06 b_table b_table_x89)
elif [ ${#scenes[@]} -eq 0 ]; then
  scenes=(s1 s1_w20 s1_w22 s1_w24 s1_x45 s1_w20x45 s1_w22x45 s1_w24x45 s2 s2_side30 s2_back80 s2_both s2_s30b84 s2_s34b80)
fi
for v in "${scenes[@]}"; do
  scene=$v
  [ -f "bench/scene_variants/$v.yaml" ] && scene=bench/scene_variants/$v.yaml
  python -m armaware_ros.evaluation.benchmark --arm "$ARM" --scene "$scene" --methods "$METHODS" \
    --objects "$OBJECTS" --grasps-per-object 10 --seed 0 --dataset data/benchmark_objects --workers "$WORKERS" \
    --threads 1 --work "$OUT/work_${ARM}_$v" --out "$OUT/bench_${ARM}_$v.json" --no-plot "${gsr[@]}"
done
python - "$OUT" "$ARM" "${scenes[@]}" <<'PY'
import json, sys
out, arm, scenes = sys.argv[1], sys.argv[2], sys.argv[3:]
keys = ("CFR", "RFR", "FR", "GSR", "SR", "OSR")
runs = {v: json.load(open(f"{out}/bench_{arm}_{v}.json"))["methods"] for v in scenes}
both = all("guided" in m for m in runs.values())
print("| scene | " + ("guided " + " / ".join(keys) + " | " if both else "") + "RS " + " / ".join(keys) + " |"
      + (" RFR guided / RS | FR guided / RS |" if both else ""))
print("|---|---|" + ("---|---|---|" if both else ""))
for v, m in runs.items():
    r = m["rs"]
    row = f"| {v} | "
    if both:
        row += " / ".join(f"{m['guided'][k]:.1f}" for k in keys) + " | "
    row += " / ".join(f"{r[k]:.1f}" for k in keys) + " |"
    if both:
        g = m["guided"]
        row += f" {g['RFR'] / max(r['RFR'], 1e-9):.2f}x | {g['FR'] / max(r['FR'], 1e-9):.2f}x |"
    print(row)
PY
