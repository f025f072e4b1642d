#!/usr/bin/env bash
# Every figure of docs/results.md (issue 6), in priority order. Resumable: rerun to continue.
#   bench/arm_aware_campaign.sh [OBJECTS] [PHASE]
# OBJECTS: held-out objects of data/benchmark_objects (default 220: the dataset's test split plus
#   meshes the dataset never used). PHASE: baselines (RS on all objects, PD and PSR on the first
#   80: they do not depend on the guidance options), guided (the guided variants, added to the
#   same per-object files), fit_rule (guided and RS with fit_keeps_feasibility, added to the main
#   tables' per-object files), after_fit (guided with guidance_after_fit 0 / 5 / 10 / 20 (the default), the same way),
#   ranked (guided and RS judged on the 10 of 40 candidates grasp_server returns, ranked feasible first
#   then by the evaluator: what a task planner gets), sweeps, throughput (run it alone: it times), or all (default). WEIGHTS (env): grasp-model weights (default models/grasp_model.pt);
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
# "panda s1" is the Panda's own S1 (config/scenes/s1_corridor_panda.yaml; bench_scene.ARM_SCENE_ALIASES).
PAIRS=("ur5 s1" "ur5 b" "ur5 r" "ur5 s2" "ur5 s3" "panda s1" "panda s4")
if [[ "$PHASE" == baselines || "$PHASE" == all ]]; then
  # RS everywhere; PD and PSR (ten times slower than RS) on the first 80 objects of S1, B, R.
  for s in s1 b r; do bench --arm ur5 --scene "$s" --objects 80 --methods rs,pd,psr --no-plot \
    --out ".cache/bench/baselines_ur5_$s.json"; done
  for p in "${PAIRS[@]}"; do set -- $p; bench --arm "$1" --scene "$2" --methods rs --no-plot \
    --out ".cache/bench/rs_$1_$2.json"; done
fi
if [[ "$PHASE" == guided || "$PHASE" == all ]]; then
  # Main tables (paper Tab. I-IV) on all objects; the baselines above come from the per-object files.
  for s in s1 s2 s3 b r; do bench --arm ur5 --scene "$s" --methods guided,rs; done
  for s in s1 s4; do bench --arm panda --scene "$s" --methods guided,rs; done
  # Guided against PD and PSR (paper Tab. V) and the ablations, on the first 80 objects.
  bench --arm ur5 --scene s1 --objects 80 --methods guided,rs,pd,psr --out docs/results/bench_ur5_s1_pd_psr.json
  bench --arm ur5 --scene b --objects 80 --out docs/results/bench_ur5_b_ablation.json \
    --methods "guided,rs,guided[use_reach=false],guided[use_collision=false],pd,psr"
  bench --arm ur5 --scene r --objects 80 --out docs/results/bench_ur5_r_ablation.json \
    --methods "guided,rs,guided[use_collision=false],guided[use_joint=false],pd,psr"
fi
if [[ "$PHASE" == fit_rule || "$PHASE" == all ]]; then
  # The cloud fit kept only where it leaves a feasible grasp feasible, for guided and RS alike.
  for p in "${PAIRS[@]}"; do set -- $p; bench --arm "$1" --scene "$2" --no-plot \
    --methods 'guided,rs,guided[fit_keeps_feasibility=true],rs[fit_keeps_feasibility=true]' \
    --out "docs/results/bench_$1_$2_fit_rule.json"; done
fi
if [[ "$PHASE" == after_fit || "$PHASE" == all ]]; then
  # Guidance after the cloud fit for the candidates the fit left infeasible (sphere / IK verdict);
  # the row without it takes no reach steps either (the UR5's default since the twenty-second session).
  # Both arms' default is 20 steps (since the twenty-fourth / twenty-seventh sessions): "guided" is that row.
  for p in "${PAIRS[@]}"; do set -- $p; bench --arm "$1" --scene "$2" --no-plot \
    --methods 'guided[guidance_after_fit=0,reach_steps_after_fit=0],rs,guided[guidance_after_fit=5],guided[guidance_after_fit=10],guided' \
    --out "docs/results/bench_$1_$2_after_fit.json"; done
fi
if [[ "$PHASE" == ranked || "$PHASE" == all ]]; then
  # The service's output: each method samples grasp_server's default 40 candidates with its fit rule
  # (config/grasp_server.yaml), the 10 it would return are judged. Its own work folders: the main
  # tables' samples stay as they are.
  for p in "${PAIRS[@]}"; do set -- $p; bench --arm "$1" --scene "$2" --candidates-per-object 40 \
    --methods 'guided[fit_keeps_feasibility=true],rs[fit_keeps_feasibility=true]' \
    --tag ranked40 --no-plot --out "docs/results/bench_$1_$2_ranked.json"; done
  # ... and PD / PSR ranked the same way on the first 80 objects of S1, B and R (paper Tab. V).
  for s in s1 b r; do bench --arm ur5 --scene "$s" --objects 80 --candidates-per-object 40 --tag ranked40 --no-plot \
    --methods 'guided[fit_keeps_feasibility=true],rs[fit_keeps_feasibility=true],pd[fit_keeps_feasibility=true],psr[fit_keeps_feasibility=true]' \
    --out "docs/results/bench_ur5_${s}_pd_psr_ranked.json"; done
fi
if [[ "$PHASE" == sweeps || "$PHASE" == all ]]; then
  # Ablations and the IK-count sweep on the first 40 objects, the other sweeps (paper Appendix
  # A-B, A-C) on the first 20, the lambda_c x eta_lambda heat map and T_N on the first 12.
  X=(--extra --dataset data/benchmark_objects --workers "${WORKERS:-2}" "${W[@]}")
  bench --arm ur5 --scene s1 --objects 40 --tag ablation --out docs/results/ablation_ur5_s1.json \
    --methods "guided,guided[nullspace_projection=true],guided[gradient_at=xt],guided[hand_spheres=false]"
  IK=(--scene s1 --param num_ik_solutions --values 2,4,8 --objects 40)
  $PY.sweep --arm ur5 "${IK[@]}" "${X[@]}"
  # The paper's reading of its IK-2 collapse (a varying order of the solutions): the branches nearest
  # q_cur kept instead of the solver's first ones, with the defaults and with Algorithm 1 alone (no start
  # noise choice, no steps after the fit).
  PLAIN="start_noise_choices=1,guidance_after_fit=0,reach_steps_after_fit=0"
  $PY.sweep --arm ur5 "${IK[@]}" --fixed ik_order=nearest --suffix nearest "${X[@]}"
  $PY.sweep --arm ur5 "${IK[@]}" --fixed "$PLAIN" --suffix plain "${X[@]}"
  $PY.sweep --arm ur5 "${IK[@]}" --fixed "$PLAIN,ik_order=nearest" --suffix plain_nearest "${X[@]}"
  # ... and the valid branches first, as an IK that returns only its valid solutions
  $PY.sweep --arm ur5 "${IK[@]}" --fixed ik_order=valid_first --suffix valid_first "${X[@]}"
  $PY.sweep --arm ur5 "${IK[@]}" --fixed "$PLAIN,ik_order=valid_first" --suffix plain_valid_first "${X[@]}"
  # ... and a numeric IK (config/arms/ur5_dls.yaml: DLS from 8 seeds, of which K are kept)
  $PY.sweep --arm ur5_dls "${IK[@]}" "${X[@]}"
  $PY.sweep --arm ur5_dls "${IK[@]}" --fixed "$PLAIN" --suffix plain "${X[@]}"
  $PY.sweep --arm ur5 --scene s1 --param kappa --values 20,50,100,500 --objects 20 --no-rs "${X[@]}"
  $PY.sweep --arm ur5 --scene b --param alpha --values 0.1,0.3,0.5,0.7,0.9 --objects 20 --no-rs "${X[@]}"
  $PY.sweep --arm ur5 --scene r --param lambda_s --values 0.1,0.25,1,10,100 --objects 20 --no-rs "${X[@]}"
  $PY.sweep --arm ur5 --scene s1 --param lambda_c_init --values 3,30,300 --param2 eta_lambda --values2 0,300,3000 \
    --objects 12 --no-rs "${X[@]}"
  $PY.sweep --arm ur5 --scene s1 --param num_inference_steps --values 5,10,15,20 --objects 12 --no-rs "${X[@]}"
  $PY.case_study --arm ur5 "${W[@]}"
fi
if [[ "$PHASE" == throughput || "$PHASE" == all ]]; then
  $PY.throughput --arms ur5,panda --scene s1 "${W[@]}"
fi
$PY.report
