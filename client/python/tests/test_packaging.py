"""The package as a user installs it: `pip install --no-build-isolation ./client/python` from a
clone into a venv made with --system-site-packages, with no index (no network), the stubs generated
at build time; then, from a folder outside the clone, grasp_client imports from the venv, predicts
against a server of local_server(), and runs the example project of examples/pytest-local-server.

The clone is a scratch copy of client/python (without its generated stubs, build folder or tests)
beside links to proto/, scripts/ and CMakeLists.txt, so that the build cannot find stubs made
earlier and writes nothing into the source tree."""
import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import pytest

from conftest import ROOT, SERVER_BIN

SKIPPED = shutil.ignore_patterns("_generated", "_engine*", "build", "*.egg-info", "tests", "__pycache__")


def fresh_clone(where: pathlib.Path, with_proto: bool = True) -> pathlib.Path:
    (where / "client").mkdir(parents=True)
    shutil.copytree(ROOT / "client" / "python", where / "client" / "python", ignore=SKIPPED)
    if with_proto:
        for name in ("proto", "scripts", "CMakeLists.txt"):
            (where / name).symlink_to(ROOT / name)
    return where


def user_env(**extra):
    """No PYTHONPATH (nothing of the clone on the path), no index and no cache for pip."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "GRASP_SOURCE_DIR")}
    env.update(PIP_NO_INDEX="1", PIP_NO_CACHE_DIR="1", PIP_DISABLE_PIP_VERSION_CHECK="1", **extra)
    return env


def run(command, cwd, env=None, timeout=180):
    out = subprocess.run([str(c) for c in command], cwd=str(cwd), env=env or user_env(), capture_output=True,
                         text=True, timeout=timeout)
    return out


@pytest.fixture(scope="module")
def venv(tmp_path_factory):
    """(python of the venv, a folder outside the clone) with grasp_client installed from a clone."""
    base = tmp_path_factory.mktemp("packaging")
    clone = fresh_clone(base / "clone")
    home = base / "elsewhere"
    home.mkdir()
    made = run([sys.executable, "-m", "venv", "--system-site-packages", base / "venv"], home)
    assert made.returncode == 0, made.stderr
    python = base / "venv" / "bin" / "python"
    installed = run([python, "-m", "pip", "install", "--no-build-isolation", clone / "client" / "python"], home)
    assert installed.returncode == 0, installed.stdout[-3000:] + installed.stderr[-3000:]
    return python, home


def test_installed_package_imports_and_predicts_from_outside_the_clone(venv):
    python, home = venv
    code = ("import pathlib, sys\n"
            "import grasp_client\n"
            "from grasp_client.testing import local_server\n"
            "where = pathlib.Path(grasp_client.__file__).resolve()\n"
            "assert where.is_relative_to(pathlib.Path(sys.prefix).resolve()), where\n"
            "assert (where.parent / '_generated' / 'grasp' / 'v1' / 'types_pb2.py').is_file()\n"
            "help(grasp_client.BatchResult)\n"
            "with local_server() as server:\n"
            "    p = server.client.predict({'contacts': [\n"
            "        {'positionM': {'y': -0.035}, 'normal': {'y': 1.0}, 'frictionCoefficient': 1.0},\n"
            "        {'positionM': {'x': -0.021, 'y': 0.02}, 'normal': {'x': 0.72413793, 'y': -0.68965517},\n"
            "         'frictionCoefficient': 1.0},\n"
            "        {'positionM': {'x': 0.021, 'y': 0.02}, 'normal': {'x': -0.72413793, 'y': -0.68965517},\n"
            "         'frictionCoefficient': 1.0}],\n"
            "        'weights': {'preset': 'WEIGHT_PRESET_KH'}, 'gripForceN': 5.0})\n"
            "    print('grip', round(p.grip_force, 6), 'thumb', p.forces[0].round(3).tolist())\n")
    out = run([python, "-c", code], home, user_env(GRASP_SERVER_BIN=SERVER_BIN))
    assert out.returncode == 0, out.stderr
    assert "grip 5.0 thumb" in out.stdout
    assert "(N, 3, 3) N, in O" in out.stdout, "help() does not show the arrays' shapes, units and frames"
    cli = run([python, "-m", "grasp_client", "--help"], home)
    assert cli.returncode == 0 and "evaluate" in cli.stdout, cli.stderr


def test_an_installed_package_says_local_engine_is_unavailable(venv):
    """pip install builds no C++: the wheel has no grasp_client._engine, and LocalEngine() says so
    and what to use instead (docs/python.md)."""
    python, home = venv
    code = ("import grasp_client\n"
            "assert not grasp_client.local_engine_available()\n"
            "try:\n"
            "    grasp_client.LocalEngine()\n"
            "except RuntimeError as e:\n"
            "    print(e)\n")
    out = run([python, "-c", code], home)
    assert out.returncode == 0, out.stderr
    assert "LocalEngine is unavailable in this install" in out.stdout and "use GraspClient" in out.stdout


def test_the_example_project_tests_against_its_own_server(venv):
    """examples/pytest-local-server, copied outside the clone, run by the venv's pytest: its
    conftest's grasp_server fixture and local_server() come from the installed package."""
    python, home = venv
    project = home / "my-project"
    shutil.copytree(ROOT / "examples" / "pytest-local-server", project,
                    ignore=shutil.ignore_patterns("__pycache__"))
    out = run([python, "-m", "pytest", "-q", "-p", "no:cacheprovider", "."], project,
              user_env(GRASP_SERVER_BIN=SERVER_BIN))
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "2 passed" in out.stdout


def test_the_walkthrough_runs_with_the_installed_package(venv, shared_server, tmp_path):
    """examples/walkthrough.py run by the venv's python from outside the clone takes the installed
    grasp_client (nothing of the clone on its path; the data file is read from the clone) and,
    with no LocalEngine in a pip install, a server."""
    python, home = venv
    out = run([python, ROOT / "examples" / "walkthrough.py"], home,
              user_env(GRASP_ADDRESS=shared_server.address, GRASP_WALKTHROUGH_OUT=str(tmp_path)), timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    installed_at = pathlib.Path(python).parents[1].resolve()  # the venv (its python links to /usr/bin)
    used = out.stdout.split("grasp_client from ", 1)[1].splitlines()[0]
    assert pathlib.Path(used).is_relative_to(installed_at), used
    assert (tmp_path / "fitted.csv").is_file() and (tmp_path / "summary.json").is_file()


def test_the_build_finds_the_clone_or_says_where_to_look(venv, tmp_path):
    """client/python away from its clone: a clear error; GRASP_SOURCE_DIR names the clone."""
    python, _ = venv
    alone = fresh_clone(tmp_path / "alone", with_proto=False) / "client" / "python"
    command = [python, "-m", "pip", "wheel", "--no-build-isolation", "--no-deps", "-w", tmp_path / "dist",
               alone]
    failed = run(command, tmp_path)
    assert failed.returncode != 0
    assert "set GRASP_SOURCE_DIR" in failed.stdout + failed.stderr, failed.stdout[-3000:] + failed.stderr[-3000:]
    built = run(command, tmp_path, user_env(GRASP_SOURCE_DIR=str(ROOT)))
    assert built.returncode == 0, built.stdout[-3000:] + built.stderr[-3000:]
    (wheel,) = (tmp_path / "dist").glob("grasp_client-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "grasp_client/_generated/grasp/v1/grasp_service_pb2_grpc.py" in names
    assert "grasp_client/_generated/grasp_health/health_pb2.py" in names
    assert "grasp_client/testing.py" in names


def test_the_stub_tools_come_from_the_environment(tmp_path):
    """GRASP_PROTOC (a command, words split), GRASP_GRPC_PYTHON_PLUGIN and GRASP_GRPC_PROTO_DIR, as
    docs/python.md tells a conda environment to set them; a missing health.proto is named."""
    log = tmp_path / "protoc.log"
    wrapper = tmp_path / "my-protoc"
    wrapper.write_text(f'#!/bin/sh\necho "$@" >> {log}\nexec protoc "$@"\n')
    wrapper.chmod(0o755)
    grpc_proto = tmp_path / "grpc-proto"
    (grpc_proto / "grpc" / "health" / "v1").mkdir(parents=True)
    shutil.copy("/usr/share/grpc-proto/grpc/health/v1/health.proto", grpc_proto / "grpc" / "health" / "v1")
    env = user_env(GRASP_PROTOC=f"env {wrapper}", GRASP_GRPC_PYTHON_PLUGIN="/usr/bin/grpc_python_plugin",
                   GRASP_GRPC_PROTO_DIR=str(grpc_proto))
    out = run([ROOT / "scripts" / "gen-python-stubs", tmp_path / "stubs"], tmp_path, env)
    assert out.returncode == 0, out.stderr
    calls = log.read_text().splitlines()
    assert len(calls) == 2 and all("--plugin=protoc-gen-grpc_python=/usr/bin/grpc_python_plugin" in c for c in calls)
    assert (tmp_path / "stubs" / "grasp" / "v1" / "grasp_service_pb2_grpc.py").is_file()
    assert (tmp_path / "stubs" / "grasp_health" / "health_pb2_grpc.py").is_file()
    env["GRASP_GRPC_PROTO_DIR"] = str(tmp_path / "nowhere")
    out = run([ROOT / "scripts" / "gen-python-stubs", tmp_path / "stubs2"], tmp_path, env)
    assert out.returncode != 0
    assert "grpc/health/v1/health.proto not found (install grpc-proto, or set GRASP_GRPC_PROTO_DIR)" in out.stderr
