# An experiment beyond the paper, queued last in grid.sh: PushGrasp-v0 at the fast profile with the
# paper's hyper-parameters and piecewise reward, except that every push value is halved
# (0.3/0.5/0.7 -> 0.15/0.25/0.35). Under the paper's values a push that moves one object far
# enough earns 0.7 every time, and pushing forever is worth 0.7 / (1 - 0.6) = 1.75, more than one
# sure grasp (+1): the seed-0 model pushes a lone cube until the episode ends
# (docs/results/new_physics/README.md). Halved, pushing forever is worth 0.35 / 0.4 = 0.875 < 1,
# and in clutter a grasp that succeeds with probability p beats the best push once 2p - 1 > 0.35,
# p > 0.675 (against p > 0.85 with the paper's values): the trap is smaller, not gone.
PushGrasp-v0:
  n_timesteps: 3000
  policy: PushGraspPolicy
  env_kwargs:
    heightmap_size: 112
    camera_image_size: [320, 240]
    num_rotations: 16
    reward_kwargs:
      bands: [[0.10, 0.24, 0.15], [0.24, 0.40, 0.25], [0.40, 1.00, 0.35]]
  policy_kwargs:
    num_rotations: 16
    backbone: small
    input_zoom: 2
    precision: bf16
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
