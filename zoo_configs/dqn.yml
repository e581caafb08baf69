# RL-Zoo entries for SB3's plain DQN with PushGraspPolicy (fast profile sizes):
#   python -m rl_zoo3.train --algo dqn --env PushGrasp-v0 --gym-packages sb3_pushgrasp --conf-file zoo_configs/dqn.yml
# Plain DQN computes the Q value of every action of the sampled states in training (16 rotations
# of every trunk per sample); PushGraspDQN (sb3-pushgrasp train) trains only the executed maps.
PushGrasp-v0: &dqn
  n_timesteps: 3000
  policy: PushGraspPolicy
  env_kwargs:
    heightmap_size: 112
    camera_image_size: [320, 240]
    num_rotations: 16
  policy_kwargs: "dict(num_rotations=16, backbone='small', input_zoom=2, precision='auto', rotation_chunk=16)"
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

PushGraspSingleView-v0: *dqn
GraspOnly-v0: *dqn
PushGraspSingleReward-v0: *dqn
# The project's method (docs/design.md §6a): pushes paid only for a gain in graspability, and a push
# that gained nothing learnt with no future value; gamma 0.5 (VPG's) and one training scene in four
# packed, as the PushGraspDQN configs (plain DQN has no exploration option: its epsilon picks any pixel).
PushGraspGain-v0:
  <<: *dqn
  gamma: 0.5
  env_kwargs:
    heightmap_size: 112
    camera_image_size: [320, 240]
    num_rotations: 16
    scenario: "random:3,packed:1"
