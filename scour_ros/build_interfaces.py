"""Build the `scour_msgs` ROS 2 interface package into the current venv with plain CMake.

No colcon exists on PyPI. The wheels' exported CMake files name the manylinux build's
`/opt/python/cp311-cp311/...` include paths; they are repointed to this interpreter's Python and
numpy include directories first (idempotent). Usage: ``python -m scour_ros.build_interfaces``.
Skips the build when the installed package is newer than every source file (``--force`` rebuilds).
"""

from __future__ import annotations

import argparse
import glob
import os
import shutil
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

PACKAGE = "scour_msgs"
SOURCE = Path(__file__).resolve().parent.parent / "msgs_schema" / "interfaces" / PACKAGE
MANYLINUX_PY = "/opt/python/cp311-cp311/include/python3.11"
MANYLINUX_NUMPY = "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"


def prefix() -> Path:
    return Path(sys.prefix)


def repoint_exports(venv: Path) -> int:
    """Rewrite manylinux include paths in the wheels' *Export.cmake files; returns files changed."""
    import numpy

    py_inc = sysconfig.get_paths()["include"]
    np_inc = numpy.get_include()
    changed = 0
    for path in glob.glob(str(venv / "share" / "*" / "cmake" / "*Export*.cmake")):
        text = Path(path).read_text()
        if MANYLINUX_PY in text or MANYLINUX_NUMPY in text:
            Path(path).write_text(text.replace(MANYLINUX_NUMPY, np_inc).replace(MANYLINUX_PY, py_inc))
            changed += 1
    return changed


def installed_stamp(venv: Path) -> Path:
    return venv / "share" / PACKAGE / ".scourwatch-build-stamp"


def up_to_date(venv: Path) -> bool:
    stamp = installed_stamp(venv)
    if not stamp.exists():
        return False
    newest = max(p.stat().st_mtime for p in SOURCE.rglob("*") if p.is_file())
    return stamp.stat().st_mtime >= newest and (venv / "share" / PACKAGE / "msg").is_dir()


def build(force: bool = False) -> int:
    venv = prefix()
    if not force and up_to_date(venv):
        print(f"{PACKAGE}: up to date in {venv}")
        return 0
    cmake = shutil.which("cmake", path=str(venv / "bin")) or shutil.which("cmake")
    if not cmake:
        print("build_interfaces: cmake not found (pip install cmake ninja)", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    n = repoint_exports(venv)
    if n:
        print(f"repointed {n} exported CMake files to {sysconfig.get_paths()['include']}")
    build_dir = venv / "build" / PACKAGE
    shutil.rmtree(build_dir, ignore_errors=True)
    env = dict(os.environ)
    env["AMENT_PREFIX_PATH"] = str(venv)
    env["CMAKE_PREFIX_PATH"] = str(venv)
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    gen = ["-G", "Ninja"] if shutil.which("ninja", path=str(venv / "bin")) else []
    configure = [
        cmake, "-S", str(SOURCE), "-B", str(build_dir), *gen,
        f"-DCMAKE_INSTALL_PREFIX={venv}", f"-DPython3_EXECUTABLE={sys.executable}",
        f"-DPYTHON_EXECUTABLE={sys.executable}", "-DBUILD_TESTING=OFF", "-DCMAKE_BUILD_TYPE=Release",
    ]  # fmt: skip
    for step in (
        configure,
        [cmake, "--build", str(build_dir), "-j", "2"],
        [cmake, "--install", str(build_dir)],
    ):
        result = subprocess.run(step, env=env, capture_output=True, text=True)
        if result.returncode != 0:
            log = build_dir / "failed.log"
            log.parent.mkdir(parents=True, exist_ok=True)
            log.write_text(result.stdout + result.stderr)
            tail = (result.stdout + result.stderr).strip().splitlines()[-15:]
            print(f"build_interfaces: {' '.join(step[:2])} failed (full log: {log})", file=sys.stderr)
            print("\n".join(tail), file=sys.stderr)
            return 1
    installed_stamp(venv).parent.mkdir(parents=True, exist_ok=True)
    installed_stamp(venv).touch()
    print(f"{PACKAGE}: built and installed into {venv} in {time.perf_counter() - t0:.0f} s")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--force", action="store_true", help="rebuild even if up to date")
    return build(force=ap.parse_args().force)


if __name__ == "__main__":
    sys.exit(main())
