"""The ``sb3-pushgrasp`` command: ``scene`` writes the picture, bad input exits 2 with one line."""

from __future__ import annotations

import subprocess
import sys

import cv2
import pytest

from sb3_pushgrasp.cli import main


@pytest.mark.parametrize(("rig", "cameras"), [("dual", 2), ("single", 1)])
def test_scene_writes_picture_per_camera(tmp_path, capsys, rig, cameras):
    out = tmp_path / "scene.png"
    assert main(["scene", "--scenario", "gathering", "--rig", rig, "--seed", "2", "--profile", "fast", "--out", str(out)]) == 0
    picture = cv2.imread(str(out))
    assert picture is not None
    assert picture.shape[:2] == (round(3.5 * (cameras + 1) * 90), round(8.4 * 90))  # a row per camera, one fused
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


def test_command_reference_is_the_parser():
    """docs/commands.md is generated from the parser: every command and option, as ``--help``
    gives them. Regenerate it with ``markdown_commands()`` when the parser changes."""
    from pathlib import Path

    from sb3_pushgrasp.cli import build_parser, markdown_commands

    reference = (Path(__file__).resolve().parents[1] / "docs" / "commands.md").read_text(encoding="utf-8")
    block = reference.split("<!-- commands:start -->\n", 1)[1].split("<!-- commands:end -->", 1)[0]
    assert block == markdown_commands(), "docs/commands.md is stale: paste markdown_commands() into it"
    for name, sub in next(a for a in build_parser()._actions if hasattr(a, "choices") and a.choices).choices.items():
        assert f"### `sb3-pushgrasp {name}`" in block
        for action in sub._actions:
            for flag in action.option_strings:
                assert flag in block or action.dest == "help", (name, flag)


def test_every_command_prints_its_help(capsys):
    from sb3_pushgrasp.cli import DESCRIPTIONS

    for name in [n for n in DESCRIPTIONS if n != "zoo"]:  # zoo hands --help to RL-Zoo
        with pytest.raises(SystemExit) as stopped:
            main([name, "--help"])
        assert stopped.value.code == 0 and f"usage: sb3-pushgrasp {name}" in capsys.readouterr().out
