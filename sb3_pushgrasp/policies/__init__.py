"""Torch side (no PyBullet): rotation utilities for the rotated-input Q-network."""
