# Arm-aware guided sampling (armaware_ros.guidance): defaults of every option the paper
# studies (Algorithm 1, Sec. III-B/C, Appendix A-B/C). Loaded by
# armaware_ros.guidance.options.load_sampler_options; keyword overrides win.
num_inference_steps: 10        # T_N, DDIM steps
num_ik_solutions: null         # IK branches used (null: all the arm's solver returns: UR5 8, Panda 10)
ik_order: solver               # which branches num_ik_solutions keeps: solver = the solver's fixed order (a UR5
                               #   branch keeps its index as the pose moves); nearest = the branches nearest
                               #   q_cur (else home) in joints, as an IK that sorts its solutions by distance to
                               #   its seed, so the kept set changes with the pose (the paper's "varying order");
                               #   valid_first = the exact, in-limit branches first, in the solver's order, as an IK
                               #   that returns its valid solutions only (docs/results.md, "Thirty-third session")
gradient_at: x0                # x0: grad g at the predicted clean pose x0_hat (paper default) | xt: at the noisy x_t
nullspace_projection: false    # project grad g onto the null space of "keep the palm centre fixed"
# How grad g becomes a step (issue 6). "vector": the paper's update read literally,
# x_{t-1} = x_{t-1}^DDIM - (beta_t / 2) clip(dg/dv) with v the normalized 9-D vector; in v a
# translation is scaled by s = 0.1 m twice, so the step is mostly a rotation about the wrist,
# and pushed hard it carries the hand away from the object (S1: palm 0.37 m off, GSR 0).
# "pose": a step in metric pose units, translation (m) and rotation (rad) clipped separately,
# about the guidance_pivot, taken on x0_hat and re-noised with DDIM's own noise
# (apply_at: x0), repeated guidance_iterations times per denoising step. UR5, all 76 test
# objects x 10, pose / vector / RS: S1 FR 41.3 / 25.7 / 11.8 %, GSR 38.5 / 35.4 / 33.3 %;
# S2 FR 39.6 / 30.3 / 12.0, GSR 40.2 / 44.8 / 46.2; S3 FR 47.0 / 33.6 / 12.4, GSR 39.5 / 39.6 / 45.7.
guidance_space: pose           # pose | vector
gradient_clip: 1.0             # vector: max norm of dg/dv per candidate (null: off); also PSR's clip
pose_step_gain: 0.0005         # pose: step = -gain (G_p, G_w / guidance_length^2) before the clips (m^2)
guidance_length: 0.1           # pose: metres per radian of the step's metric (the UR5's: 0.05, arms)
max_step_m: 0.001              # pose: max translation per step (m; null: off)
max_step_m_after_fit: null     # pose: the translation clip of the guidance after the fit (null: max_step_m). 5 mm:
                               #   S2 FR 60.2 -> 71.9 %, S1 68.0 -> 72.4, but S2 GSR 0.84x RS (220 objects, docs/results.md)
max_step_rad: 0.2              # pose: max rotation per step (rad; null: off); the UR5's is 2.0 (arms, at the end)
max_step_rad_end: null         # pose: the rotation clip at the last denoising step and after the fit, linear from
                               #   max_step_rad at the first (null: max_step_rad throughout; with compile_constraints
                               #   each clip value compiles the pose step once more). Pilots: docs/results.md
guidance_pivot: object         # pose: rotate about the object's cloud centroid (object) or the wrist origin (wrist)
apply_at: x0                   # pose: x0 = move x0_hat, x_{t-1} = DDIM from it (the step times sqrt(abar_prev));
                               #   xt = add the step to x_{t-1} as the paper's update does
step_schedule: constant        # pose: constant | beta (each step times beta_t / 2, as the paper's update)
guidance_iterations: 5         # pose: steps per denoising step, g re-evaluated (and lambda_c updated) after each
                               #   (the UR5's: 2, arms)
# Self-recurrence (Universal Guidance, Bansal et al. 2023): each guided denoising step is taken
# self_recurrence more times, each from its own result taken back to x_t, so that the model
# predicts again from the pose the guidance moved; within the first self_recurrence_steps
# denoising steps (null: all guided steps). self_recurrence_noise: fresh (q(x_t | x_{t-1}), new
# noise) | predicted (DDIM inversion with the step's own predicted noise). Each round costs a
# network call and guidance_iterations evaluations more. Off: at 10 steps every variant lost FR in
# S1 (UR5, 40 objects: 71.2 % without, 50.0-65.2 with) and GSR in S2 (docs/results.md, "Self-recurrence").
self_recurrence: 0
self_recurrence_steps: null
self_recurrence_noise: fresh
# true: the further guidance iterations of a step evaluate g at the IK branch of the step's q*
# only (Algorithm 1 picks q* once per step) instead of over the whole IK set: one configuration
# per pose instead of 8 / 10. UR5, 1000 candidates, paired (bench/throughput_pair.py, thirteenth
# session): 483-520 -> 672-801 grasps/s at the same feasible counts; 220 benchmark objects: guided
# FR within 1.3 points of the default in S1-S3, 2-3 points lower in B and R. Panda: 440-485 ->
# 536-670 grasps/s but FR 5-6 points lower (a Panda branch is a q7 sample). docs/results.md,
# "Branch per step". Off by default.
branch_per_step: false
# true: within a denoising step, a candidate that a guidance iteration's evaluation finds feasible (sphere
# / IK verdict) takes no further iteration of that step, and the further evaluations take only the others
# (the first iteration, the paper's one step, still moves every candidate). Panda, 1000 candidates,
# paired twice (bench/throughput_pair.py, twenty-eighth session): 276 / 242 -> 290 / 281 grasps/s eager,
# 392 / 386 -> 423 / 424 compiled, feasible 891 -> 904 of 1000 (docs/results.md, "Twenty-eighth
# session"). The Panda's default (arms), not the UR5's.
iterations_until_feasible: false
# The start noise chosen from start_noise_choices draws per candidate (guided only; the paper's "improved
# initial sampling", its future work): each draw is denoised start_noise_steps DDIM steps without guidance
# (null: all, so x0_hat is the unguided sample) and the one with the lowest g is kept, then the guided
# sampling starts from it (guidance/start_noise.py). 8 since the twenty-third session: 40 objects, FR
# UR5 S1 71.2 -> 88.0 %, S2 58.2 -> 69.5, S3 89.0 -> 98.0, B 96.8 -> 98.8, R 84.5 -> 90.0 (AJP 0.77 ->
# 0.56), Panda S1 34.2 -> 71.8, S4 37.5 -> 58.0, GSR within 5.4 points; RS with the same choice (the
# control, baseline_start_noise_choices: 8) reaches S1 53.0 / S2 44.8 %. A 1000-candidate S1 request:
# UR5 2.2 -> 2.9 s for 700 -> 906 sphere / IK-feasible, Panda 2.8 -> 3.8 s for 402 -> 735 (AVX2 machine;
# docs/results.md, "Start noise choice"). 1: off.
start_noise_choices: 8
start_noise_steps: null
# N below T_N: the draws are denoised by an N-step DDIM schedule of their own, to the end, instead of T_N's
# (null: T_N's; start_noise_steps must then be null). 5 halves the choice's network calls, the largest part
# of its cost, but its chosen start noises are slightly worse: 220 objects, SR lower in five of seven
# scenes (by up to 2.0 points) and OSR in six (by 0.45-1.4: UR5 S1 / S2 90.45 / 90.9 -> 90.0 / 90.0, Panda
# S1 90.9 -> 89.55; twenty-seventh session, docs/results.md "A coarser schedule for the choice"). Off.
start_noise_inference_steps: null
# shared: the K x B draws of a request are one pool and its B candidates start from the pool's B best
# (a candidate's draws may all be kept, another's none); candidate: each keeps the best of its own K.
# shared since the twenty-fourth session, at the same cost: 40 objects, FR UR5 S1 88.0 -> 90.75 %,
# S2 69.5 -> 72.5, S3 98.0 -> 97.0, B 98.75 -> 98.25, R 90.0 -> 91.75, Panda S1 71.75 -> 76.0, S4 58.0 ->
# 66.0 (docs/results.md, "Start noise choice").
start_noise_pool: shared
# The choice's score adds w (-log P(success)) of the model's own grasp evaluator at the unguided sample
# (its regressor's joints) to g: a zero-order use of the evaluator, where its gradient ("Evaluator
# guidance" below) lost FR and GSR. 0.05 since the twenty-fourth session, 220 objects (the UR5's
# earlier 6 steps after the fit), UR5 FR / GSR / OSR
# S1 88.7 / 49.7 / 90.5 -> 88.6 / 51.1 / 91.4, S2 74.7 / 49.5 / 86.4 -> 73.3 / 53.1 / 88.6, S3 94.6 /
# 49.5 / 88.2 -> 94.5 / 52.1 / 90.0; 0.15 raises GSR further (S3 54.5) at 1-4 points of FR. 0: g alone.
start_noise_evaluator: 0.05
baseline_start_noise_choices: 1   # the same for RS, PD and PSR: 1, plain RS as the paper's baseline
# Evaluator guidance (the paper's conclusion: "evaluator-based gradient guidance" to keep grasp
# quality): the pose step descends g + w (-log P(success)) of the model's own grasp evaluator, at the
# regressor's joints while denoising and the fitted ones after the fit (guidance/grasp_quality.py).
# evaluator_guidance: w while denoising; evaluator_guidance_after_fit: w in the steps after the fit
# (null: evaluator_guidance). Off: UR5, 40 objects, every weight tried (0.1 / 0.3 / 1) lost FR and
# GSR in S1 and S2 (S1 71.2 / 48.1 -> 64.5 / 46.1 at 0.1), and with the constraints off it raised no
# grasp's success in B (docs/results.md, "Evaluator guidance").
evaluator_guidance: 0.0
evaluator_guidance_after_fit: null
guided_steps: null             # guide only the first N denoising steps (null: all)
unguided_final_steps: 0        # (the UR5's: 1, arms) leave the last N denoising steps to the model, unguided (docs/results.md, "Unguided final step")
unguided_first_fraction: 0.4   # leave this share of the first denoising steps (rounded down: 4 of 10, 2 of the fast mode's 5) to
                               #   the model, unguided: the chosen start noise's unguided sample is near feasible already, and an
                               #   unguided step costs no constraint evaluation (0.4 since the twenty-eighth session, docs/results.md
                               #   "Twenty-eighth session"; 0: every step guided)
lambda_c_init: 30.0            # initial constraint weight lambda_c
eta_lambda: 300.0              # dual learning rate: lambda_c += eta_lambda * f_c(x, q*) after each step (the UR5's and the Panda's: 0, arms)
alpha: 0.7                     # f_c = alpha f_reach + (1 - alpha) f_colli; 0.7 from the B sweep (docs/results.md)
kappa: 100.0                   # softplus sharpness of f_colli (1/m)
lambda_s: 1.0                  # weight of the joint-proximity penalty f_joint (used when q_cur is given) (the UR5's: 0.25, arms)
lambda_q: 0.05                 # damping of the pseudo-inverse (J^T J + lambda_q^2 I)^-1 J^T
rotation_weight: 0.1           # metres per radian in f_reach = 1/2 (|dp|^2 + w^2 |drot|^2)
use_reach: true                # the "w/o" ablations switch one constraint off
use_collision: true
use_joint: true
self_collision: false          # the robot against itself: the clearance of the arm config's self_collision_pairs joins the collision term (off: the paper's constraints; docs/results.md "Self-collision term")
                               #   costs the Panda two thirds of its eager throughput at 1000 candidates (144 against 427 grasps/s, docs/results.md "Thirty-sixth session")
self_collision_gradient: true  # with self_collision: false leaves the term out of grad g, so that it only chooses q* among the IK branches
self_collision_margin: 0.0     # m added to the pairs' sphere clearance, as the spheres over-cover the links (the Panda's: 0.015, arms; its link 5 and 7 spheres are never 17 mm apart)
hand_spheres: true             # the hand's spheres (at x, with predicted joints) join the collision term
# torch.compile the constraint evaluation (IK set, FK, clearance, costs, gradient). Tens of poses
# (the service): one graph, 2-3x faster, where the ~600 eager kernels' fixed cost dominates. From
# 256 poses on: two graphs around the eager part of the branch pruning (seventeenth session);
# 1000 candidates paired (bench/throughput_pair.py, eighteenth session): UR5 702 -> 1102, Panda
# 529 -> 845 grasps/s, the same feasible counts. The same samples to float rounding. Compiles
# 30-90 s per variant on first use in a process (with / without q_cur, with / without gradient)
# and once more at the first new batch size, so it is off by default (grasp_server parameter
# compile_constraints).
compile_constraints: false
# Fit every finished grasp to the observed cloud before it is judged (armaware_ros.model.cloud_fit,
# the same for every method): back the hand off until clear, close the fingers to first contact.
# Unguided, 77 test objects x 40: GSR 57.1 % with it, 41.3 % without (docs/model.md).
fit_to_cloud: true
# The fit sees the cloud, not the scene: its backoff or a closing finger can touch an obstacle
# (220 objects: guided FR 2-5 points lower, GSR 14-15 higher, docs/results.md). true: keep the fit
# only where it does not turn a sphere / IK-feasible grasp infeasible (one more constraint
# evaluation). 220 objects, every method with it, with the guidance after the fit below: guided FR
# +0.3 to +0.9 points (R +5.5), RS +0.2 to +3.0, so every FR ratio is lower (docs/results.md);
# off here. grasp_server turns it on, judged by its own collision verdict (docs/service.md).
fit_keeps_feasibility: false
# Guided sampling only: up to this many pose-guidance steps after the cloud fit, at the fitted hand
# joints, for the candidates the fit left infeasible (sphere / IK verdict), each until it is feasible:
# the fit is scene-blind and undid part of the guidance. 5 from the 220-object runs of 0 / 5 / 10 / 20
# (docs/results.md, "Guidance after the fit"): UR5 FR S1-S3 38.6 / 36.7 / 39.2 -> 46.9 / 46.9 / 54.0 %
# with every GSR ratio to RS >= 0.9 (10 and 20 raise FR further and take S3's below). 0: off.
guidance_after_fit: 5          # the UR5's and the Panda's: 20 (arms)
# Then up to this many more steps for the candidates the IK still does not reach (the reached ones
# that still collide stay where they are). 30, on 220 objects: UR5 B RFR 97.6 -> 99.9 % (2.005x RS,
# CFR 95.9, GSR 1.01x), S1 / S2 / R FR unchanged, Panda S1 / S4 FR +2.5 / +6.1 points at GSR 0.95 /
# 0.99x RS; throughput: UR5 about 1 % compiled (with its stop below, since the twenty-second session: the UR5's
# default, 30), Panda -15 to -19 % (docs/results.md, "Reach steps after the fit"). Only with the
# reach term on (use_reach). 0: off.
reach_steps_after_fit: 0       # the UR5's: 30 (arms)
reach_stop_alternating: false  # with reach steps: a candidate whose q* goes back to the IK branch it left the step before
                               # stops there for good (the UR5's: true, arms; docs/results.md, "Reach steps after the fit")
refit_after_guidance: false     # fit the moved grasps once more (pilots: less FR, more GSR, docs/results.md)
refit_keeps_feasibility: false  # with it: keep the refit only where it leaves a sphere / IK-feasible grasp feasible
# Feasibility verdicts of the sphere / IK model reported with every candidate.
reach_tol_m: 0.005
reach_tol_rad: 0.02
# Baselines on the same backbone.
pd_joint_samples: 8            # PD: initial joint samples per candidate (best one kept after the first projection)
pd_iterations: 3               # PD: differential-IK iterations per denoising step
psr_iterations: 20             # PSR: refinement steps after sampling
psr_step: 0.05                 # PSR: step size on grad g in the normalized pose space
# Per-arm settings, over the ones above for that arm (load_sampler_options(arm=...); ArmAwareSampler
# and grasp_server pass the arm's name). The UR5 (sixteenth session, docs/results.md "Unguided final
# step"): rotation four times cheaper in the step's metric (guidance_length 0.05) with steps up to
# 2 rad, the last denoising step left to the model, which re-forms the grasp at the turned approach,
# 6 steps after the fit, and lambda_s 0.25 (the joint term's rotation is four times cheaper too:
# at lambda_s 1 R's FR fell from 77.5 to 41.5 % on 20 objects). 220 objects, against the fifteenth
# session's UR5 settings (max_step_rad 0.5 and the top level's): S1 / S2 / S3 FR 49.2 / 50.2 / 62.9
# -> 68.0 / 60.2 / 85.6 % with GSR ratios to RS 1.01 / 0.91 / 0.96 and SR +3.6 to +12.9 points, R FR
# 73.3 -> 84.5 %; B CFR 99.0 -> 95.6 %, S2 OSR 82.7 -> 80.0 %. 6 steps after the fit: at 7 S2's GSR
# ratio is 0.89, at 5 B's CFR 94.3 %. 20 since the twenty-fourth session: with the start noise choice
# scoring by the evaluator, GSR has room to give (220 objects: S1 / S2 / S3 FR 88.55 / 73.3 / 94.5 ->
# 93.2 / 86.05 / 98.6 %, GSR ratios to RS 1.11 / 1.06 / 1.01 -> 1.07 / 0.96 / 0.99, S2's 85 % met; B CFR
# 97.1 -> 99.95 %, R FR 88.3 -> 98.5 % (docs/results.md, "A shared pool, and the evaluator in the choice").
# Since the twenty-second session the UR5 also takes up to 30 reach steps after those, with its stop
# where q* alternates: B's RFR 97.9 -> 99.9 % (2.006x RS), S1-S3 and R FR within 0.8 points, at about
# 1 % of the compiled throughput (220 objects, docs/results.md "Reach steps after the fit").
# Since the twenty-fifth session the UR5 takes 2 guidance iterations per denoising step instead of 5,
# without the dual update (eta_lambda 0: lambda_c stays at lambda_c_init): with the start noise choice
# and the 20 steps after the fit, the guidance while denoising had become more than the grasps need, and
# the rerun sweeps of lambda_c x eta_lambda and of T_N pointed there. 220 objects, FR / GSR / SR / OSR,
# S1 93.2 / 49.2 / 45.9 / 91.8 -> 94.3 / 52.6 / 49.6 / 90.45, S2 86.05 / 48.2 / 41.5 / 88.2 -> 97.0 /
# 49.9 / 48.4 / 90.9, S3 98.6 / 51.0 / 50.3 / 90.5 -> 99.05 / 56.3 / 55.7 / 94.1, B RFR 99.91 -> 99.95 %
# at CFR 99.91, R FR 98.5 -> 98.1 at AJP 0.552 -> 0.456 rad², at fewer constraint evaluations
# (docs/results.md, "Fewer guidance iterations, no dual update"). The Panda's S1 FR falls from 74.5 to 62.2 %
# with both (220 objects), so it keeps 5 and the dual update.
# The Panda kept the top level until the twenty-seventh session: on 20 objects every one of the UR5's
# variants lowered its FR or GSR. Since then it takes no dual update and 20 steps after the fit (its 5
# iterations stay): the steps after the fit repair what the fixed lambda_c leaves. 220 objects, FR / GSR
# / SR / OSR, S1 74.5 / 48.1 / 35.8 / 86.4 -> 83.3 / 47.5 / 39.55 / 90.9, S4 67.2 / 41.6 / 28.0 / 80.9 ->
# 76.8 / 40.8 / 31.3 / 83.2; 20 steps with the dual update 88.6 / 44.9 / 39.8 / 88.6 and 76.1 / 39.5 /
# 30.05 / 81.8 (docs/results.md, "The Panda without the dual update").
# Since the twenty-eighth session the Panda's iterations end, per candidate and denoising step, at the
# first that finds it feasible (iterations_until_feasible): 220 objects, S1 / S4 FR 83.3 / 76.8 -> 84.1 /
# 77.0 %, SR 39.55 / 31.3 -> 40.1 / 32.0, OSR 90.9 / 83.2 -> 90.0 / 84.1, 8-10 % more compiled grasps
# per second paired (docs/results.md, "Twenty-eighth session"). The UR5's 2 iterations keep the earlier
# behaviour (one pair: 5 % faster compiled, 6 % slower eager; its tables not rerun).
arms:
  ur5:
    guidance_iterations: 2
    eta_lambda: 0.0
    guidance_length: 0.05
    max_step_rad: 2.0
    unguided_final_steps: 1
    guidance_after_fit: 20
    lambda_s: 0.25
    reach_steps_after_fit: 30
    reach_stop_alternating: true
  panda:
    self_collision_margin: 0.015   # with self_collision: the sphere verdict then flags 12.9 % of random configurations, MuJoCo 12.5 % (docs/results.md "Self-collision term")
    eta_lambda: 0.0
    guidance_after_fit: 20
    iterations_until_feasible: true
