# The shipped grasp model (models/grasp_model.pt):
#   python -m armaware_ros.model.train --config config/training/grasp_model.yaml
# Resume an interrupted run from .cache/training/grasp_model/checkpoint.pt with --resume.
# About 0.2 s per step on one core of the 2-core machine (see docs/model.md).
data_root: data/grasps
views: 8             # partial clouds per object, rendered and cached by the dataset loader
cloud_points: 512    # points per cloud = the encoder's input size
camera_resolution: [320, 240]  # a quarter of the camera's pixels: 4x faster to render, same clouds after FPS
val_fraction: 0.05   # training objects held out for validation losses (never the test split)
seed: 0
steps: 6000
clouds_per_batch: 16
grasps_per_cloud: 32       # successful grasps per cloud: diffusion + joint losses
eval_grasps_per_cloud: 32  # half successes, half failures: evaluator loss
lr: 1.0e-3
min_lr: 5.0e-5
warmup_steps: 200
weight_decay: 1.0e-4
grad_clip: 1.0
ema_decay: 0.999
joint_input_noise: 0.02
loss_weights: {diffusion: 1.0, joints: 0.5, evaluator: 0.5}
checkpoint_every: 250
eval_every: 250
threads: 1
run_dir: .cache/training/grasp_model
output: models/grasp_model.pt
model: {}            # GraspModelConfig overrides (architecture); defaults in grasp_model.py
