# Issue 46, item 3: access.yml (beside this file: slot blend, training memory with shear pushes,
# exploration "access", next-state values stored) whose memory also chooses a grasp only where both
# open pads land on free space (memory_grasps: pads, exploration.PadRoomGrasps, docs/design.md §8),
# in training and when deployed. access.yml's models evaluated with that rule (evaluate
# --memory-grasps pads) cleared far more slots than by the plain protocol. Passed by grid.sh (stage pads).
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
  exploration: access
  training_memory: 2
  memory_pushes: shear
  next_values: acted
  memory_grasps: pads
