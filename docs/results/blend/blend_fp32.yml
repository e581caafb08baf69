# The blend grid's config (issues 28 and 29): docs/results/franka_hand/fast_fp32.yml (the fast profile,
# precision pinned to fp32) with every method trained on the scenes of pilot aid F, kept by the
# 60-scene rule (docs/results.md): per episode random 3 times in 4, packed once. The same training
# scenes and budget for the project's method and the paper's four. Passed by grid.sh (--config).
PushGrasp-v0: &fast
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
# The project's method (docs/design.md §6a) as pilot design C + aid F: gamma 0.5, exploration "beside"
# (docs/results/pilot_gain/packed_blend.yml, the same entry).
PushGraspGain-v0:
  <<: *fast
  gamma: 0.5
  exploration: beside
