# Issue 46, item 3: memory.yml (beside this file: training_memory 2) exploring its pushes with
# Danielczuk et al. 2018's boundary shear (exploration: shear, docs/design.md §8): an object that
# touches another is pushed along their boundary from beyond its end, else the beside push. On slot
# scenes a bar could be grasped after 11 of 32 such pushes, after 2 of 32 beside pushes
# (benchmarks/push_access.py). Everything else as memory.yml. Passed by grid.sh (stage shear).
PushGraspGain-v0:
  n_timesteps: 3000
  policy: PushGraspPolicy
  env_kwargs:
    heightmap_size: 112
    camera_image_size: [320, 240]
    num_rotations: 16
    scenario: "random:2,packed:1,slot:1"
  policy_kwargs:
    num_rotations: 16
    backbone: small
    input_zoom: 2
    precision: fp32
    rotation_chunk: 16
  learning_rate: 1.0e-4
  gamma: 0.5
  buffer_size: 3000
  learning_starts: 50
  batch_size: 4
  train_freq: 1
  gradient_steps: 1
  target_update_interval: 100
  exploration_fraction: 0.5
  exploration_initial_eps: 0.65
  exploration_final_eps: 0.1
  exploration: shear
  training_memory: 2
