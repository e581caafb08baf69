"""keep_heap: freed memory stays mapped, so the next allocation faults no pages in (glibc only)."""

from __future__ import annotations

import os
import platform
import subprocess
import sys

import pytest

from sb3_pushgrasp.allocator import MALLOC_ENV

PROBE = """
import resource, sys
import numpy as np
from sb3_pushgrasp.allocator import keep_heap
set_now = keep_heap() if sys.argv[1] == "keep" else None
def churn(rounds):  # a forward pass's pattern: a few large buffers, touched, then all freed
    for _ in range(rounds):
        blocks = [np.ones(20 << 17) for _ in range(3)]  # three 20 MB arrays
        del blocks
churn(2)
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
churn(20)
print(set_now, resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def _faults(mode: str, **env: str) -> tuple[str, int]:
    clean = {key: value for key, value in os.environ.items() if key not in MALLOC_ENV}
    out = subprocess.run([sys.executable, "-c", PROBE, mode], env={**clean, **env}, capture_output=True, text=True,
                         check=True).stdout.split()
    return out[0], int(out[1])


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="mallopt is glibc's")
def test_keep_heap_stops_the_page_faults_of_freed_and_retaken_buffers():
    _, default = _faults("default")
    was_set, kept = _faults("keep")
    assert was_set == "True"
    assert default > 10_000 and kept < default / 20, (default, kept)  # 20 rounds of 60 MB
    was_set, _ = _faults("keep", MALLOC_TRIM_THRESHOLD_="131072")  # the user's own setting stands
    assert was_set == "False"
