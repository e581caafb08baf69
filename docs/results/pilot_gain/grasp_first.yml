# Pilot design E of issue 28: PushGraspGain-v0 at the fast profile (design C, beside.yml: the design the pilot chose)
# with Xu et al.'s grasp-first phase: the first 500 actions are grasps (PushGraspDQN grasp_first).
PushGraspGain-v0:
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
    precision: fp32  # pinned: what "auto" gave the pilot's first runs (a CPU without native bf16); same training on any CPU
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
  grasp_first: 500
