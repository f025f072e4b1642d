#!/usr/bin/env bash
# Every figure of docs/results.md (issue 6), in priority order. Resumable: rerun to continue.
#   bench/arm_aware_campaign.sh [OBJECTS] [PHASE]
# OBJECTS: held-out objects of data/benchmark_objects (default 220: the dataset's test split plus
#   meshes the dataset never used). PHASE: baselines (RS, PD, PSR: they do not depend on the
#   guidance options), guided (the guided variants, added to the same per-object files), sweeps,
#   or all (default). WEIGHTS (env): grasp-model weights (default models/grasp_model.pt);
#   WORKERS (env): processes per benchmark (default 2).
set -euo pipefail
cd "$(dirname "$0")/.."
N="${1:-220}"
PHASE="${2:-all}"
PY="nice -n 10 .venv/bin/python -m armaware_ros.evaluation"
W=()
[[ -n "${WEIGHTS:-}" ]] && W=(--weights "$WEIGHTS")
G=(--objects "$N" --grasps-per-object 10 --seed 0 --dataset data/benchmark_objects --workers "${WORKERS:-2}" "${W[@]}")
bench() { $PY.benchmark "${G[@]}" "$@"; }
if [[ "$PHASE" == baselines || "$PHASE" == all ]]; then
  bench --arm ur5 --scene s1 --methods rs,pd,psr
  bench --arm ur5 --scene b --methods rs,pd,psr
  bench --arm ur5 --scene r --methods rs,pd,psr
  for s in s2 s3; do bench --arm ur5 --scene "$s" --methods rs; done
  for s in s1 s4; do bench --arm panda --scene "$s" --methods rs; done
fi
if [[ "$PHASE" == guided || "$PHASE" == all ]]; then
  # Main tables (paper Tab. I-V); the baselines above are reused from the per-object files.
  bench --arm ur5 --scene s1 --methods guided,rs,pd,psr
  bench --arm ur5 --scene b --methods "guided,rs,guided[use_reach=false],guided[use_collision=false],pd,psr"
  bench --arm ur5 --scene r --methods "guided,rs,guided[use_collision=false],guided[use_joint=false],pd,psr"
  for s in s2 s3; do bench --arm ur5 --scene "$s" --methods guided,rs; done
  for s in s1 s4; do bench --arm panda --scene "$s" --methods guided,rs; done
fi
if [[ "$PHASE" == sweeps || "$PHASE" == all ]]; then
  # Ablations and sweeps (paper Appendix A-B, A-C, IK count) on the first 40 objects.
  S=(--objects 40)
  X=()
  [[ -n "${WEIGHTS:-}" ]] && X=(--extra --weights "$WEIGHTS")
  bench --arm ur5 --scene s1 --objects 40 --methods "guided,guided[nullspace_projection=true],guided[gradient_at=xt]" \
    --tag ablation --out docs/results/ablation_ur5_s1.json
  $PY.sweep --arm ur5 --scene s1 --param num_ik_solutions --values 2,4,8 "${S[@]}" "${X[@]}"
  $PY.sweep --arm ur5 --scene s1 --param kappa --values 10,50,100,500 "${S[@]}" --no-rs "${X[@]}"
  $PY.sweep --arm ur5 --scene b --param alpha --values 0.1,0.3,0.5,0.7,0.9 "${S[@]}" --no-rs "${X[@]}"
  $PY.sweep --arm ur5 --scene r --param lambda_s --values 0.1,1,10,100 "${S[@]}" --no-rs "${X[@]}"
  $PY.case_study --arm ur5 "${W[@]}"
  $PY.throughput --arms ur5,panda --scene s1 "${W[@]}"
  $PY.report
fi
