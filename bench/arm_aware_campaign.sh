#!/usr/bin/env bash
# Every figure of docs/results.md (issue 6), in priority order. Resumable: rerun to continue.
#   bench/arm_aware_campaign.sh [OBJECTS]       (default: all 76 test objects of grasps_v1)
set -euo pipefail
cd "$(dirname "$0")/.."
N="${1:-200}"
PY="nice -n 10 .venv/bin/python -m armaware_ros.evaluation"
G="--objects $N --grasps-per-object 10 --seed 0"
# Calibration of the constrained scenes: RS feasible rate without the execution check.
for s in s1 s2 s3; do $PY.benchmark --arm ur5 --scene "$s" --methods rs $G --no-gsr --tag calib \
  --out "docs/results/calib_ur5_$s.json" --no-plot; done
for s in s1 s4; do $PY.benchmark --arm panda --scene "$s" --methods rs $G --no-gsr --tag calib \
  --out "docs/results/calib_panda_$s.json" --no-plot; done
# Main tables (paper Tab. I, II, III, IV, V).
$PY.benchmark --arm ur5 --scene s1 --methods guided,rs,pd,psr $G
$PY.benchmark --arm ur5 --scene b --methods "guided,rs,guided[use_reach=false],guided[use_collision=false],pd,psr" $G
$PY.benchmark --arm ur5 --scene r --methods "guided,rs,guided[use_collision=false],guided[use_joint=false],pd,psr" $G
$PY.benchmark --arm ur5 --scene s2 --methods guided,rs $G
$PY.benchmark --arm ur5 --scene s3 --methods guided,rs $G
$PY.benchmark --arm panda --scene s1 --methods guided,rs $G
$PY.benchmark --arm panda --scene s4 --methods guided,rs $G
# Ablations and sweeps (paper Appendix A-B, A-C, IK count).
$PY.benchmark --arm ur5 --scene s1 --methods "guided,guided[nullspace_projection=true],guided[gradient_at=xt]" $G \
  --tag ablation --out docs/results/ablation_ur5_s1.json
$PY.sweep --arm ur5 --scene s1 --param num_ik_solutions --values 2,4,8 --objects "$N"
$PY.sweep --arm ur5 --scene s1 --param lambda_c_init --values 30,300,3000 --param2 eta_lambda --values2 0,300,3000 \
  --objects "$N" --no-rs
$PY.sweep --arm ur5 --scene s1 --param kappa --values 10,50,100,500 --objects "$N" --no-rs
$PY.sweep --arm ur5 --scene b --param alpha --values 0.1,0.3,0.5,0.7,0.9 --objects "$N" --no-rs
$PY.sweep --arm ur5 --scene r --param lambda_s --values 0.1,1,10,100 --objects "$N" --no-rs
$PY.sweep --arm ur5 --scene s1 --param num_inference_steps --values 5,10,15,20 --objects "$N" --no-rs
# Case study, throughput, report.
$PY.case_study --arm ur5
$PY.throughput --arms ur5,panda --scene s1
$PY.report
