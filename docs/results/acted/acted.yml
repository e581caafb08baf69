# Issue 48, item 2: the project's method as the blend grid trained it (docs/results/blend/blend_fp32.yml,
# PushGraspGain-v0: the fast profile in fp32, 3000 actions, random 3 : packed 1, gamma 0.5, exploration
# beside) with VPG's stored labels as its next-state values (next_values: acted, docs/design.md §8)
# instead of the target network's. Compared with the blend grid's three seeds of the exact rule.
# Passed by grid.sh beside this file (--config).
PushGraspGain-v0:
  n_timesteps: 3000
  policy: PushGraspPolicy
  env_kwargs:
    heightmap_size: 112
    camera_image_size: [320, 240]
    num_rotations: 16
    scenario: "random:3,packed:1"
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
  exploration: beside
  next_values: acted
