"""Torch + SB3 side (no PyBullet): trunks, rotation, FCNs, the Q-network and the policy."""
