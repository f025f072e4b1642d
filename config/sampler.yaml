# Arm-aware guided sampling (armaware_ros.guidance): defaults of every option the paper
# studies (Algorithm 1, Sec. III-B/C, Appendix A-B/C). Loaded by
# armaware_ros.guidance.options.load_sampler_options; keyword overrides win.
num_inference_steps: 10        # T_N, DDIM steps
num_ik_solutions: null         # IK branches used (null: all the arm's solver returns: UR5 8, Panda 10)
gradient_at: x0                # x0: grad g at the predicted clean pose x0_hat (paper default) | xt: at the noisy x_t
nullspace_projection: false    # project grad g onto the null space of "keep the palm centre fixed"
gradient_clip: 1.0             # max norm of grad g per candidate in the normalized 9-D pose space (null: off)
lambda_c_init: 30.0            # initial constraint weight lambda_c
eta_lambda: 300.0              # dual learning rate: lambda_c += eta_lambda * f_c(x, q*) after each step
alpha: 0.5                     # f_c = alpha f_reach + (1 - alpha) f_colli
kappa: 100.0                   # softplus sharpness of f_colli (1/m)
lambda_s: 1.0                  # weight of the joint-proximity penalty f_joint (used when q_cur is given)
lambda_q: 0.05                 # damping of the pseudo-inverse (J^T J + lambda_q^2 I)^-1 J^T
rotation_weight: 0.1           # metres per radian in f_reach = 1/2 (|dp|^2 + w^2 |drot|^2)
use_reach: true                # the "w/o" ablations switch one constraint off
use_collision: true
use_joint: true
hand_spheres: true             # the hand's spheres (at x, with predicted joints) join the collision term
# Feasibility verdicts of the sphere / IK model reported with every candidate.
reach_tol_m: 0.005
reach_tol_rad: 0.02
# Baselines on the same backbone.
pd_joint_samples: 8            # PD: initial joint samples per candidate (best one kept after the first projection)
pd_iterations: 3               # PD: differential-IK iterations per denoising step
psr_iterations: 20             # PSR: refinement steps after sampling
psr_step: 0.05                 # PSR: step size on grad g in the normalized pose space
