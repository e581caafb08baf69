# Issue 46, item 3: the project's method of slot_blend.yml (beside this file) trained with the
# failure memory in its greedy actions and its push rule, training_memory: 2 (docs/design.md §8:
# no action tried again in a scene it did not change; after 2 grasps refused by an unchanged scene
# the best untried push), so that it pushes where its grasps fail while it learns, as it acts when
# deployed. Everything else as slot_blend.yml's PushGraspGain-v0. Passed by grid.sh (stage memory).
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
  exploration: beside
  training_memory: 2
