"""The settotalmass deprecation of gymnasium's HalfCheetah asset is hidden; other MuJoCo warnings are not."""

import os
import subprocess
import sys
import warnings

import pytest

from sb3_options.common.mujoco_warnings import mujoco_warning_handler

pytest.importorskip("mujoco")

SCRIPT = "import sb3_options, gymnasium as gym; env = gym.make('HalfCheetah-v5'); env.reset(seed=0); env.close()"


def test_halfcheetah_creation_is_quiet(tmp_path):
    result = subprocess.run([sys.executable, "-c", SCRIPT], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "settotalmass" not in result.stderr + result.stdout
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_opt_out_keeps_mujoco_output(tmp_path):
    env = {**os.environ, "SB3_OPTIONS_MUJOCO_WARNINGS": "all"}
    result = subprocess.run([sys.executable, "-c", SCRIPT], cwd=tmp_path, capture_output=True, text=True, timeout=120, env=env)
    assert result.returncode == 0, result.stderr
    assert "settotalmass" in result.stderr + result.stdout


def test_other_warnings_become_runtime_warnings():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mujoco_warning_handler("compiler attribute 'settotalmass' is deprecated and will be removed")
        mujoco_warning_handler("Nan, Inf or huge value in QACC at DOF 0")
    assert [str(w.message) for w in caught] == ["MuJoCo: Nan, Inf or huge value in QACC at DOF 0"]
    assert caught[0].category is RuntimeWarning


def test_blocked_mujoco_import_does_not_break_sb3_options():
    code = "import sys; sys.modules['mujoco'] = None; import sb3_options; print('ok')"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and result.stdout.strip() == "ok", result.stderr
