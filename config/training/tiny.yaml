# A two-step smoke run on a handful of objects (used by test/test_training.py); the
# test overrides run_dir / output to a temporary folder.
data_root: data/grasps
views: 2
camera_resolution: [320, 240]
cloud_points: 512
max_objects: 3
val_fraction: 0.0
seed: 0
steps: 2
clouds_per_batch: 2
grasps_per_cloud: 4
eval_grasps_per_cloud: 4
warmup_steps: 1
checkpoint_every: 1
eval_every: 1
threads: 1
run_dir: .cache/training/tiny
output: .cache/training/tiny/grasp_model.pt
model:
  feature_dim: 32
  sa1: [32, 8, [16, 16]]
  sa2: [8, 8, [16, 32]]
  global_mlp: [32]
  denoiser_hidden: 32
  denoiser_blocks: 1
  time_dim: 16
  regressor_hidden: [32]
  evaluator_hidden: [512, 256]
