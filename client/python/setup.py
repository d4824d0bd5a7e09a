"""The build of grasp_client's wheel (metadata in pyproject.toml): the grpc stubs are generated
from the clone's proto/ by scripts/gen-python-stubs into the wheel's grasp_client/_generated, and the
version is the CMake project's. The clone is found two folders up (client/python/../..), or where
GRASP_SOURCE_DIR says."""
import os
import pathlib
import re
import shutil
import subprocess

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = pathlib.Path(__file__).resolve().parent


def source_dir() -> pathlib.Path:
    root = pathlib.Path(os.environ.get("GRASP_SOURCE_DIR") or HERE.parent.parent).resolve()
    if not (root / "proto" / "grasp" / "v1").is_dir() or not (root / "scripts" / "gen-python-stubs").is_file():
        raise SystemExit(f"grasp_client's build needs the grasp clone (proto/ and scripts/gen-python-stubs), "
                         f"not found at {root}: install from the clone (pip install ./client/python) or set "
                         "GRASP_SOURCE_DIR to it")
    return root


def version() -> str:
    cmake = (source_dir() / "CMakeLists.txt").read_text(encoding="utf-8")
    return re.search(r"project\(grasp VERSION ([0-9.]+)", cmake).group(1)


class BuildWithStubs(build_py):
    """build_py, then the stubs into the build folder; a stale build folder's modules are dropped
    first (setuptools would otherwise ship a module since deleted from the source)."""

    def run(self):
        shutil.rmtree(os.path.join(self.build_lib, "grasp_client"), ignore_errors=True)
        super().run()
        out = os.path.join(self.build_lib, "grasp_client", "_generated")
        subprocess.run([str(source_dir() / "scripts" / "gen-python-stubs"), out], check=True)


setup(version=version(), cmdclass={"build_py": BuildWithStubs})
