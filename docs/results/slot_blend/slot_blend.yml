# Issue 46, item 2: the blend grid's config (docs/results/blend/blend_fp32.yml: the fast profile in
# fp32, 3000 actions) with the slot family in the training scenes: per episode random 2 times in 4,
# packed once, slot once (sim/slot_scenes.py: bars pressed between rails, which no grasp frees until
# a push slides them out). The same scenes and budget for the project's method and grasp only.
# Passed by grid.sh beside this file (--config).
PushGrasp-v0: &fast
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
  gamma: 0.6
  buffer_size: 3000
  learning_starts: 50
  batch_size: 4
  train_freq: 1
  gradient_steps: 1
  target_update_interval: 100
  exploration_fraction: 0.5
  exploration_initial_eps: 0.65
  exploration_final_eps: 0.1
  exploration: object

PushGraspSingleView-v0: *fast
GraspOnly-v0: *fast
PushGraspSingleReward-v0: *fast
# The project's method (docs/design.md §6a): gamma 0.5, exploration "beside", as in the blend grid.
PushGraspGain-v0:
  <<: *fast
  gamma: 0.5
  exploration: beside
