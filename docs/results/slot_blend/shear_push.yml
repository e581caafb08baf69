# Issue 46, item 3: memory.yml (beside this file: the base run's learner, exploration beside, with
# training_memory: 2) whose memory push, after 2 grasps refused by an unchanged scene, is the best
# untried boundary-shear push (memory_pushes: shear, docs/design.md §8: an object touching another
# pushed along their boundary from beyond its end; any push where none is left), in training and
# when deployed. The base run's model with this rule at deployment only cleared 3 of 24 slot
# episodes (benchmarks/slot_diagnosis.py shear-rule), its own protocol 1. Passed by grid.sh (stage
# shearpush). Next-state values stored when first computed (next_values: acted, as the main job's
# config: as good as the exact targets over 3 seeds, docs/results/acted, at about half the time).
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
  memory_pushes: shear
  next_values: acted
