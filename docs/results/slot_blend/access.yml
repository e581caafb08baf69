# Issue 46, item 3: shear_push.yml (beside this file: the training memory whose push after 2 refused
# grasps is the best untried boundary-shear push, next-state values stored) exploring with rule
# "access" (docs/design.md §8): pushes as "shear", grasps drawn where the open pads land on free
# space (exploration.grasp_access), so that exploring grasps meet the bars a push has freed
# (benchmarks/exploring_grasps.py). Passed by grid.sh (stage access).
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
