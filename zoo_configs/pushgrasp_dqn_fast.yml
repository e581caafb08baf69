# PushGraspDQN at the fast profile: 112 x 112 heightmaps (4 mm) from two 320 x 240 cameras,
# 16 rotations, the small trunk in precision auto (bf16 where the CPU or GPU computes it natively, else fp32).
# Read by `sb3-pushgrasp train --profile fast` and `sb3-pushgrasp ablation --profile fast`.
PushGrasp-v0: &fast
  n_timesteps: 3000
  policy: PushGraspPolicy
  env_kwargs:
    heightmap_size: 112
    camera_image_size: [320, 240]
    num_rotations: 16
  policy_kwargs:
    num_rotations: 16
    backbone: small
    input_zoom: 2
    precision: auto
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
# The project's method (docs/design.md §6a): pushes paid only for a gain in graspability, and a push
# that gained nothing learnt with no future value; gamma 0.5 (VPG's). Exploration "beside": the
# pilot's design C (issue 28), chosen on training-time figures over 2 seeds; one training scene in
# four packed: aid F, kept by the pilot's rule over 2 seeds (docs/results.md). Next-state values
# stored when first computed (next_values: acted, VPG's labels, docs/design.md §8): as good over 3
# seeds as the exact targets, at a quarter of the arithmetic (docs/results/acted).
PushGraspGain-v0:
  <<: *fast
  gamma: 0.5
  exploration: beside
  next_values: acted
  env_kwargs:
    heightmap_size: 112
    camera_image_size: [320, 240]
    num_rotations: 16
    scenario: "random:3,packed:1"
