"""The ``sb3-pushgrasp`` command and the experiment tools behind it."""
