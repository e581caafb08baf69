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
# that gained nothing learnt with no future value; gamma 0.5 (VPG's). Next-state values stored when
# first computed (next_values: acted, VPG's labels, docs/design.md §8; docs/results/acted). Since
# issue 46 (docs/results/slot_blend, stage pads): slot scenes in the training blend (random 2 :
# packed 1 : slot 1), exploration "access" (boundary-shear pushes, grasps where the open pads land
# on free space), the failure memory in training (training_memory: 2, its push the best untried
# shear push) and grasps chosen only where the pads have room (memory_grasps: pads), in training
# and in predict: over 3 seeds 91-96 % grasp success on random, covering, gathering and the
# challenging suite, 29 % completion on slot scenes.
PushGraspGain-v0:
  <<: *fast
  gamma: 0.5
  exploration: access
  next_values: acted
  training_memory: 2
  memory_pushes: shear
  memory_grasps: pads
  env_kwargs:
    heightmap_size: 112
    camera_image_size: [320, 240]
    num_rotations: 16
    scenario: "random:2,packed:1,slot:1"
