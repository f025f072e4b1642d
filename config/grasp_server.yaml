# grasp_server parameters (ros2 run armaware_ros grasp_server --ros-args --params-file <this>).
# Without --params-file the node loads this file from the package's config folder.
grasp_server:
  ros__parameters:
    arm: ur5                     # config/arms/<arm>.yaml
    scene: s1_corridor           # config/scenes/<scene>.yaml
    weights: ""                  # empty: shipped weights in models/
    sampler_config: ""           # empty: config/sampler.yaml
    base_frame: base
    cloud_topic: /object_cloud
    joint_states_topic: /joint_states
    method: guided               # guided | rejection | projected | refine
    num_candidates: 40           # the paper's real-world setting
    num_grasps: 10
    ddim_steps: 10
    max_num_grasps: 1000
    max_num_candidates: 4000
    max_cloud_points: 1000000
    lambda_c: -1.0               # < 0: take lambda_c from the sampler config
    lambda_s: -1.0               # < 0: take lambda_s from the sampler config
    guidance_iterations: -1      # < 1: take guidance_iterations from the sampler config
    guidance_after_fit: -1       # < 0: take guidance_after_fit from the sampler config (UR5 20, Panda 20); 0: off (docs/service.md)
    reach_steps_after_fit: -1    # < 0: from the sampler config; then more steps for those still out of reach
    start_noise_choices: -1      # < 1: from the sampler config (8); start noises each guided candidate chooses from
    start_noise_pool: ""         # empty: from the sampler config (shared); shared | candidate
    start_noise_evaluator: -1.0  # < 0: from the sampler config (0.05); the evaluator's weight in the choice's score
    unguided_first_fraction: -1.0  # < 0: from the sampler config (0.4: 4 of 10 steps, 2 of 5); 0: every step guided
    iterations_until_feasible: -1  # -1: from the sampler config (UR5 0, Panda 1); 1: a candidate found feasible takes
                                   #   no further guidance iteration of that denoising step
    compile_constraints: false   # true: torch.compile the constraint evaluation (2-3x faster at 40 candidates;
                                 #   the warm-up compiles it, 1-3 min here, a new num_candidates recompiles once)
    fit_to_cloud: true           # fit each grasp to the cloud before it is judged (armaware_ros.model.cloud_fit)
    fit_keeps_feasibility: true  # ... but never where the fit makes a feasible grasp infeasible (the fit is scene-blind;
                                 #   judged by collision_check's verdict)
    collision_check: meshes      # feasibility's scene verdict: meshes (robot collision meshes in MuJoCo, as the
                                 #   benchmark's CFR) | spheres (the guidance's sphere model, which over-covers the links)
    regrasp_on_cloud: false
    markers_max: 10
    warm_up: true                # generations (with and without joint proximity) before the service is offered (compiles kernels)
