"""examples/python/*.py run headless at small sizes."""
import os
import pathlib
import subprocess
import sys

import holo
from conftest import ROOT

EXAMPLES = ROOT / "examples" / "python"


def run(name, *args, cwd):
    # The holo this test imported, whatever the working directory.
    path = os.pathsep.join([str(pathlib.Path(holo.__file__).resolve().parents[1]), os.environ.get("PYTHONPATH", "")])
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=path)
    result = subprocess.run([sys.executable, str(EXAMPLES / name), *map(str, args)], capture_output=True, text=True,
                            env=env, cwd=cwd)
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_focal_sweep(tmp_path):
    out = run("focal_sweep.py", "--width", 160, "--height", 90, "--points", 2000, "--frames", 1,
              "--out", tmp_path / "sweep.png", cwd=tmp_path)
    assert (tmp_path / "sweep.png").stat().st_size > 1000, out


def test_point_cloud_field(tmp_path):
    out = run("point_cloud_field.py", "--points", 40, "--width", 96, "--height", 64, cwd=tmp_path)
    assert "relative L2 difference" in out


def test_slm_loop(tmp_path):
    out = run("slm_loop.py", "--width", 160, "--height", 90, "--points", 1000, "--frames", 3,
              "--out", tmp_path / "frames", cwd=tmp_path)
    assert len(list(pathlib.Path(tmp_path / "frames").glob("phase_rgb_*"))) == 3, out
