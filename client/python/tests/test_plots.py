"""Plots are produced and are real, non-empty images; importing them leaves matplotlib's backend alone."""
import os
import subprocess
import sys

import matplotlib.image
import numpy as np

from conftest import EXAMPLE_BATCH, ROOT

from grasp_client import GraspClient, load_batch, plots


def assert_image(path):
    image = matplotlib.image.imread(str(path))
    assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100
    assert np.ptp(image[..., :3]) > 0.5, "the image is blank"


def test_force_panels_focus_map_and_error_bars(shared_server, tmp_path):
    batch = load_batch(str(EXAMPLE_BATCH))
    with GraspClient(shared_server.address) as client:
        result = client.evaluate(batch)
        contacts = batch.conditions[0].condition.contacts
        focus_map = client.valid_focus_map(contacts)
    plots.save(plots.prediction_figure(contacts, result.results[0].prediction), str(tmp_path / "forces.png"))
    plots.save(plots.batch_overview(batch, result), str(tmp_path / "batch.png"))
    fig, ax = plots.plt.subplots()
    plots.plot_valid_focus_map(ax, focus_map, contacts)
    plots.save(fig, str(tmp_path / "map.png"))
    fig, ax = plots.plt.subplots()
    plots.plot_error_bars(ax, {"setting A": result, "setting B": result}, per_finger=True)
    plots.save(fig, str(tmp_path / "errors.svg"))
    for name in ("forces.png", "batch.png", "map.png"):
        assert_image(tmp_path / name)
    assert (tmp_path / "errors.svg").read_text().startswith("<?xml")


def test_command_line_evaluates_and_plots(shared_server, tmp_path):
    out = tmp_path / "batch.png"
    run = subprocess.run([sys.executable, "-m", "grasp_client", "--address", shared_server.address, "evaluate",
                          str(EXAMPLE_BATCH), "--plot", str(out)], capture_output=True, text=True,
                         cwd=str(ROOT / "client" / "python"))
    assert run.returncode == 0, run.stderr
    assert "conditions 15   solved 15" in run.stdout
    assert_image(out)
    run = subprocess.run([sys.executable, "-m", "grasp_client", "--address", shared_server.address, "focus-map",
                          str(EXAMPLE_BATCH), str(tmp_path / "map.png"), "--condition", "8"],
                         capture_output=True, text=True, cwd=str(ROOT / "client" / "python"))
    assert run.returncode == 0, run.stderr
    assert_image(tmp_path / "map.png")
    run = subprocess.run([sys.executable, "-m", "grasp_client", "evaluate", "/nonexistent.json"],
                         capture_output=True, text=True, cwd=str(ROOT / "client" / "python"))
    assert run.returncode == 3


def test_importing_plots_leaves_the_backend_alone():
    """A notebook's or a GUI's backend stays the user's: importing plots chooses none (the
    backend asked for by matplotlib.use or MPLBACKEND stays); the command line chooses Agg."""
    code = ("import matplotlib\n"
            "matplotlib.use('svg')\n"
            "import grasp_client.plots\n"
            "assert matplotlib.get_backend() == 'svg', matplotlib.get_backend()\n"
            "from grasp_client.__main__ import main\n"
            "try:\n"
            "    main(['--help'])\n"
            "except SystemExit:\n"
            "    pass\n"
            "assert matplotlib.get_backend().lower() == 'agg', matplotlib.get_backend()\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=str(ROOT / "client" / "python"))
    assert run.returncode == 0, run.stderr
    run = subprocess.run([sys.executable, "-c", "import matplotlib, grasp_client.plots\n"
                          "assert matplotlib.get_backend() == 'pdf', matplotlib.get_backend()"],
                         capture_output=True, text=True, cwd=str(ROOT / "client" / "python"),
                         env=dict(os.environ, MPLBACKEND="pdf"))
    assert run.returncode == 0, run.stderr
