"""Pure NumPy geometry: depth to heightmaps, multi-view fusion, pixel <-> world."""
