"""PyBullet side, nothing of RL: simulator, Panda, primitives, objects, scenes, cameras."""
