# The grid's config (issues 28 and 29): zoo_configs/pushgrasp_dqn_fast.yml with precision pinned to fp32,
# what "auto" gave every run of this grid so far (a CPU without native bf16), so a run on a CPU with
# AVX512-BF16 or AMX trains the same way. Passed by grid.sh (--config).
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
# The project's method (docs/design.md §6a): pushes paid only for a gain in graspability, and a push
# that gained nothing learnt with no future value; gamma 0.5 (VPG's). Exploration "beside": the
# pilot's design C (issue 28), chosen on training-time figures over 2 seeds (docs/results.md).
PushGraspGain-v0:
  <<: *fast
  gamma: 0.5
  exploration: beside
