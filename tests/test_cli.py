"""The ``sb3-pushgrasp`` command: ``scene`` writes the picture, bad input exits 2 with one line."""

from __future__ import annotations

import subprocess
import sys

import cv2
import pytest

from sb3_pushgrasp.experiments.cli import main


@pytest.mark.parametrize(("rig", "cameras"), [("dual", 2), ("single", 1)])
def test_scene_writes_picture_per_camera(tmp_path, capsys, rig, cameras):
    out = tmp_path / "scene.png"
    assert main(["scene", "--scenario", "gathering", "--rig", rig, "--seed", "2", "--profile", "fast", "--out", str(out)]) == 0
    picture = cv2.imread(str(out))
    assert picture is not None
    panel = 240 + 22  # panel height plus label strip
    assert picture.shape[0] == panel * (cameras + 1)  # one row per camera, one for the fused maps
    assert picture.shape[1] == 2 * 320
    assert f"{rig} rig ({cameras} camera(s)" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [
    ["scene", "--scenario", "pile"],
    ["scene", "--scenario", "9U+9K", "--out", "/nonexistent-folder/x.png"],
])
def test_scene_bad_input_exits_2(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("sb3-pushgrasp scene: error:") and "Traceback" not in err


def test_python_dash_m_runs(tmp_path):
    done = subprocess.run([sys.executable, "-m", "sb3_pushgrasp", "scene", "--scenario", "pile"],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 2 and "unknown scenario 'pile'" in done.stderr
