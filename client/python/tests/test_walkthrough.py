"""The walkthrough (examples/walkthrough.py) runs whole, in process (LocalEngine) and against a
server, writes its figures and CSV, and both give the same numbers."""
import csv
import json
import os
import subprocess
import sys

import pytest

from conftest import ROOT

WALKTHROUGH = ROOT / "examples" / "walkthrough.py"


def run_walkthrough(out, address=None):
    env = {k: v for k, v in os.environ.items() if not k.startswith("GRASP_")}
    env["GRASP_WALKTHROUGH_OUT"] = str(out)
    if address:
        env["GRASP_ADDRESS"] = address
    done = subprocess.run([sys.executable, str(WALKTHROUGH)], env=env, cwd="/", capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout, json.loads((out / "summary.json").read_text())


def check_outputs(out, summary):
    for name in ("one-condition.png", "overview.png"):
        assert (out / name).stat().st_size > 10000, name
    with open(out / "fitted.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 47 and all(r["status"] == "OK" for r in rows)
    assert summary["observations"].startswith("stand-in")
    assert summary["fit_mean_error_rad"] <= summary["kh_mean_error_rad"]
    assert summary["fitted_mean_error_rad"] == pytest.approx(summary["fit_mean_error_rad"], rel=1e-9)


def test_the_walkthrough_runs_against_a_server(shared_server, tmp_path):
    stdout, summary = run_walkthrough(tmp_path, shared_server.address)
    assert f"grasp-server at {shared_server.address}" in stdout
    check_outputs(tmp_path, summary)


@pytest.mark.skipif(bool(os.environ.get("GRASP_SANITIZED")),
                    reason="the in-process engine is not built under the sanitizers (see test_local_engine.py)")
def test_the_walkthrough_runs_in_process_with_the_servers_numbers(shared_server, tmp_path):
    stdout, local = run_walkthrough(tmp_path / "local")
    assert "LocalEngine (in process)" in stdout
    check_outputs(tmp_path / "local", local)
    _, served = run_walkthrough(tmp_path / "served", shared_server.address)
    assert local == served
