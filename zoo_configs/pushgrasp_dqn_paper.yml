# PushGraspDQN at the paper's profile: 224 x 224 heightmaps (2 mm) from two 640 x 480 cameras,
# 16 rotations, four DenseNet-121 trunks with ImageNet weights, input zoom 2 (docs/design.md §7).
# pretrained: true needs the torchvision weights in the torch hub cache (or network access);
# pass a file path instead where neither is there.
PushGrasp-v0: &paper
  n_timesteps: 3000
  policy: PushGraspPolicy
  env_kwargs:
    heightmap_size: 224
    camera_image_size: [640, 480]
    num_rotations: 16
  policy_kwargs:
    num_rotations: 16
    backbone: densenet121
    pretrained: true
    input_zoom: 2
    precision: auto
    rotation_chunk: 1
  learning_rate: 1.0e-4
  gamma: 0.6
  buffer_size: 3000
  learning_starts: 50
  batch_size: 2
  train_freq: 1
  gradient_steps: 1
  target_update_interval: 100
  exploration_fraction: 0.5
  exploration_initial_eps: 0.65
  exploration_final_eps: 0.1
  exploration: object

PushGraspSingleView-v0: *paper
GraspOnly-v0: *paper
PushGraspSingleReward-v0: *paper
# The project's method (docs/design.md §6a): pushes paid only for a gain in graspability, and a push
# that gained nothing learnt with no future value; gamma 0.5 (VPG's). Exploration "beside": the
# pilot's design C (issue 28), chosen on training-time figures over 2 seeds; one training scene in
# four packed: aid F, kept by the pilot's rule over 2 seeds (docs/results.md).
PushGraspGain-v0:
  <<: *paper
  gamma: 0.5
  exploration: beside
  env_kwargs:
    heightmap_size: 224
    camera_image_size: [640, 480]
    num_rotations: 16
    scenario: "random:3,packed:1"
