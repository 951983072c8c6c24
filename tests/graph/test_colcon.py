"""Issue 16: the repository is a colcon workspace: `scour_msgs` (ament_cmake) and `scourwatch_ros`
(ament_python: every node) build with colcon from PyPI, and after `. install/setup.sh` each
installed executable answers --help from the install space (as a ROS user with Jazzy would run it).

Marked `colcon` (a minute of CMake): `make test-colcon`, run by `.ci/run`.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.support.paths import ROOT

EXECUTABLES = ("scour_sim", "scour_sensor", "scour_locator", "scour_record", "scour_replay", "scour_foxglove",
               "scourwatch")  # fmt: skip

pytestmark = pytest.mark.colcon


def _env() -> dict[str, str]:
    venv = Path(sys.prefix)
    return {
        **os.environ,
        "PATH": f"{venv / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}",
        "AMENT_PREFIX_PATH": str(venv),
        "CMAKE_PREFIX_PATH": str(venv),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
    }


def test_colcon_builds_the_workspace_and_every_installed_node_answers_help(tmp_path):
    colcon = Path(sys.prefix) / "bin" / "colcon"
    if not colcon.exists():
        pytest.fail("colcon is not installed in the venv (make install installs colcon-core and colcon-ros)")
    gen = ["-G", "Ninja"] if shutil.which("ninja", path=str(Path(sys.prefix) / "bin")) else []
    build = subprocess.run(
        [str(colcon), "--log-base", str(tmp_path / "log"), "build",
         "--base-paths", str(ROOT / "msgs_schema" / "interfaces"), str(ROOT / "ros"),
         "--build-base", str(tmp_path / "build"), "--install-base", str(tmp_path / "install"),
         "--cmake-args", f"-DPython3_EXECUTABLE={sys.executable}", "-DBUILD_TESTING=OFF", *gen],
        cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=1200,
    )  # fmt: skip
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    for pkg in ("scour_msgs", "scourwatch_ros"):
        assert (tmp_path / "install" / pkg / "share" / pkg / "package.xml").is_file(), pkg
    lib = tmp_path / "install" / "scourwatch_ros" / "lib" / "scourwatch_ros"
    for exe in EXECUTABLES:
        assert (lib / exe).is_file(), exe
        r = subprocess.run(
            ["sh", "-c", f". ./install/setup.sh && {lib / exe} --help"],
            cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert r.returncode == 0, exe + ": " + r.stderr
        assert r.stdout.startswith("usage:"), exe + ": " + r.stdout[:200]
    where = subprocess.run(
        ["sh", "-c", ". ./install/setup.sh && python -c 'import sensor_nodes, scour_msgs;"
         " print(sensor_nodes.__file__); print(scour_msgs.__file__)'"],
        cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=120,
    ).stdout.split()  # fmt: skip
    assert len(where) == 2 and all(w.startswith(str(tmp_path / "install")) for w in where), where
