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


# --- The figures' artists (issue #18): what the reader sees, not only that a file was written. ---

import dataclasses  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402

import pytest  # noqa: E402
from matplotlib.text import Annotation  # noqa: E402
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar  # noqa: E402

from grasp_client._stubs import grasp_service_pb2  # noqa: E402

PAPER = ROOT / "data" / "paper-experiment.json"
FOUR = ["thumb+0deg-AA", "thumb+0deg-AC", "thumb+0deg-CA", "thumb+0deg-CC"]


def paper_batch(**options):
    base = json.loads(PAPER.read_text())
    base["options"] = dict({"weights": {"preset": "WEIGHT_PRESET_KB"}, "gravity": True, "objectWeightN": 2.0,
                            "postureMode": "POSTURE_MODE_AVERAGE"}, **options)
    return base


def arrows(ax, kinds=("force", "internal", "observed", "net-force")):
    return [a for a in ax.texts if isinstance(a, Annotation) and (a.get_gid() or "").split(":")[0] in kinds]


def assert_arrows_inside(ax):
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    found = arrows(ax)
    assert found, "no arrow drawn"
    for a in found:
        for x, y in (a.xy, a.xyann):
            assert x0 < x < x1 and y0 < y < y1, (a.get_gid(), (x, y), (x0, x1), (y0, y1))


def scale_bar(ax):
    bars = [a for a in ax.artists if isinstance(a, AnchoredSizeBar) and a.get_gid() == "scale-bar"]
    assert len(bars) == 1
    return bars[0]


def assert_labels_clear(fig, ax):
    """The finger labels lie inside the axes and overlap neither each other, nor the scale bar, nor
    any arrow's head or tail."""
    renderer = fig.canvas.get_renderer()
    fig.canvas.draw()
    box = ax.get_window_extent(renderer)
    labels = [t for t in ax.texts if (t.get_gid() or "").startswith("label:")]
    assert len(labels) >= 3
    extents = [t.get_window_extent(renderer) for t in labels]
    bar = scale_bar(ax).get_window_extent(renderer)
    ends = [ax.transData.transform(p) for a in arrows(ax) for p in (a.xy, a.xyann)]
    for t, e in zip(labels, extents):
        assert box.x0 <= e.x0 and e.x1 <= box.x1 and box.y0 <= e.y0 and e.y1 <= box.y1, t.get_text()
        assert not e.overlaps(bar), t.get_text()
        for x, y in ends:
            assert not (e.x0 < x < e.x1 and e.y0 < y < e.y1), (t.get_text(), (x, y))
    for i in range(len(extents)):
        for j in range(i + 1, len(extents)):
            assert not extents[i].overlaps(extents[j]), (labels[i].get_text(), labels[j].get_text())


def test_grid_arrows_inside_one_scale_scale_bar_legend_and_titles(shared_server):
    """Fig. 8-A's setting (Kb, gravity, grip free: forces that pull): every arrow inside its axes,
    one arrow scale for every panel, a scale bar and a legend, the setting in the title."""
    batch = load_batch(paper_batch())
    with GraspClient(shared_server.address) as client:
        result = client.evaluate(batch)
    fig = plots.batch_overview(batch, result, limit=8)
    # One scale per view for every panel: the longest in-plane arrow (top) and the longest x-z
    # arrow, the sum of the forces included (side), drawn LONGEST_ARROW_MM long; the side view's
    # never larger than the top view's.
    shown = [r.prediction for r in result.results[:8]]
    top_largest = max(float(np.max(np.linalg.norm(np.vstack([p.forces, p.internal_forces])[:, :2], axis=1)))
                      for p in shown)
    side_largest = max(float(np.max(np.linalg.norm(np.vstack([p.forces, p.internal_forces,
                                                              p.forces.sum(axis=0, keepdims=True)])[:, [0, 2]],
                                                   axis=1))) for p in shown)
    assert fig.grasp_scales["top"] == pytest.approx(plots.LONGEST_ARROW_MM / top_largest)
    assert fig.grasp_scales["side"] == pytest.approx(min(plots.LONGEST_ARROW_MM / side_largest,
                                                         fig.grasp_scales["top"]))
    title = fig._suptitle.get_text()
    for word in ("minimum torque", "Kb", "gravity (2 N)", "grip free", "average posture"):
        assert word in title, title
    for (top, side), r in zip(fig.grasp_axes, result.results[:8]):
        for ax, view in ((top, "top"), (side, "side")):
            assert_arrows_inside(ax)
            bar = scale_bar(ax)
            assert bar.mm_per_n == fig.grasp_scales[view]
            assert bar.size_bar.get_children()[0].get_width() == pytest.approx(bar.newtons * bar.mm_per_n)
            assert bar.txt_label.get_text() == f"{bar.newtons:g} N"
            assert_labels_clear(fig, ax)
        # The arrows are the forces at the common scale, in the top view x-y, in the side view x-z.
        for i, finger in enumerate(plots.FINGERS):
            for ax, components, view in ((top, [0, 1], "top"), (side, [0, 2], "side")):
                a = next(a for a in arrows(ax) if a.get_gid() == f"force:{finger}")
                drawn = (np.array(a.xy) - np.array(a.xyann)) / fig.grasp_scales[view]
                np.testing.assert_allclose(drawn, r.prediction.forces[i, components], atol=1e-9)
        # The side view's sum of the forces balances the weight: 2 N up.
        net = next(a for a in arrows(side) if a.get_gid() == "net-force")
        assert (net.xy[1] - net.xyann[1]) / fig.grasp_scales["side"] == pytest.approx(2.0, abs=1e-6)
        assert any((t.get_gid() or "") == "label:net-force" for t in side.texts)
    labels = {t.get_text() for legend in fig.legends for t in legend.get_texts()}
    for entry in ("force", "internal force", "line of action", "force focus", "friction cone (cut by z = 0)",
                  "vertical force the cone allows (side)", "sum of the forces (side)"):
        assert entry in labels, labels
    plots.plt.close(fig)


def test_a_pulling_force_that_leaves_the_contacts_stays_in_the_axes(shared_server):
    """The index force (-0.63, 1.40) N that once vanished from a panel: it points away from the
    object, out of the contacts' box; the axes grow to hold it."""
    batch = load_batch(paper_batch())
    with GraspClient(shared_server.address) as client:
        prediction = client.evaluate(batch).results[0].prediction
    forces = prediction.forces.copy()
    forces[1] = [-0.63, 1.40, 0.0]
    pulled = dataclasses.replace(prediction, forces=forces)
    contacts = batch.conditions[0].condition.contacts
    fig, ax = plots.plt.subplots(figsize=(5, 5))
    plots.plot_prediction(ax, contacts, pulled, setting={"weights": "KB", "gravity": True, "weight_n": 2,
                                                         "grip_n": None})
    fig.tight_layout()
    index = next(a for a in arrows(ax) if a.get_gid() == "force:index")
    assert index.xy[1] > contacts[1].position_m.y * 1e3 + 20  # it does leave the contacts' box
    assert_arrows_inside(ax)
    assert ax.get_legend() is not None
    assert {"force", "internal force", "line of action", "force focus"} <= {t.get_text() for t in
                                                                            ax.get_legend().get_texts()}
    assert "Kb" in ax.get_title() and "gravity (2 N)" in ax.get_title() and "grip free" in ax.get_title()
    assert_labels_clear(fig, ax)
    plots.plt.close(fig)
    # And an arrow at the edge of a fixed extent is the caller's promise, not silently dropped:
    # the default extent always holds every arrow, whatever the forces.
    for scale in (0.5, 30.0, 200.0):
        fig, ax = plots.plt.subplots()
        plots.plot_prediction(ax, contacts, pulled, scale_mm_per_n=scale)
        assert_arrows_inside(ax)
        plots.plt.close(fig)


def _joint_lines(ax):
    return {line.get_gid(): line for line in ax.get_lines() if (line.get_gid() or "").startswith("finger:")}


def test_3d_view_fingertips_are_the_contacts(shared_server):
    """Per-condition postures from a real response: the 3D view's fingertips (the last point of each
    finger's segments) lie on the contacts to 1e-9 m; the palm, the cones and the forces are drawn;
    the box has equal sides."""
    batch = load_batch(paper_batch(weights={"preset": "WEIGHT_PRESET_KH"}, gravity=False, gripForceN=5.0,
                                   postureMode="POSTURE_MODE_PER_CONDITION", includeJointPositions=True))
    with GraspClient(shared_server.address) as client:
        result = client.evaluate(batch)
    ids = [c.id for c in batch.conditions]
    for cid in ("thumb+0deg-CC", "near-thumb+15mm-CC"):
        k = ids.index(cid)
        prediction = result.results[k].prediction
        assert prediction.joint_positions is not None and prediction.joint_positions.shape == (3, 5, 3)
        contacts = batch.conditions[k].condition.contacts
        fig = plots.plt.figure()
        ax = fig.add_subplot(projection="3d")
        plots.plot_hand_3d(ax, contacts, prediction, setting=batch.options)
        lines = _joint_lines(ax)
        assert sorted(lines) == sorted(f"finger:{f}" for f in plots.FINGERS)
        for i, finger in enumerate(plots.FINGERS):
            xs, ys, zs = lines[f"finger:{finger}"].get_data_3d()
            assert len(xs) == 5
            tip_m = np.array([xs[-1], ys[-1], zs[-1]]) * 1e-3
            contact = contacts[i].position_m
            np.testing.assert_allclose(tip_m, [contact.x, contact.y, contact.z], rtol=0, atol=1e-9)
            np.testing.assert_allclose(np.array([xs, ys, zs]).T * 1e-3, prediction.joint_positions[i], atol=1e-12)
        assert any(c.get_gid() == "palm" for c in ax.collections)
        assert sum(1 for c in ax.collections if (c.get_gid() or "").startswith("force:")) == 3
        assert sum(1 for line in ax.get_lines() if (line.get_gid() or "").startswith("cone:")) == 3
        spans = [np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()), np.ptp(ax.get_zlim())]
        assert spans[0] == pytest.approx(spans[1]) == pytest.approx(spans[2])
        np.testing.assert_allclose(ax.get_box_aspect() / ax.get_box_aspect()[0], [1, 1, 1])
        for name in ("Kh", "no gravity", "grip 5 N", "per-condition posture"):
            assert name in ax.get_title(), ax.get_title()
        plots.plt.close(fig)
    # Without the joint positions (a response that did not carry them) the view says so.
    bare = dataclasses.replace(result.results[0].prediction, joint_positions=None)
    fig = plots.plt.figure()
    ax = fig.add_subplot(projection="3d")
    plots.plot_hand_3d(ax, batch.conditions[0].condition.contacts, bare)
    assert not _joint_lines(ax) and "hand not drawn" in ax.get_title()
    plots.plt.close(fig)


def _summary(stats):
    """A BatchSummary whose overall and per-finger statistics are (mean deg, sd deg, count)."""
    s = grasp_service_pb2.BatchSummary()
    for mean, sd, count in stats[1:]:
        a = s.per_finger.add()
        a.count, a.mean_rad, a.sd_rad = count, math.radians(mean), math.radians(sd)
    s.overall.count, s.overall.mean_rad, s.overall.sd_rad = (stats[0][2], math.radians(stats[0][0]),
                                                             math.radians(stats[0][1]))
    return s


def test_error_bars_never_go_below_zero_and_carry_n(shared_server):
    """Fig. 11: an SD larger than its mean is clipped at 0 deg below (asymmetric bars), one that
    would pass 180 deg at 180; each bar carries its n."""
    wide = _summary([(10.0, 4.0, 141), (1.0, 3.0, 47), (20.0, 25.0, 47), (170.0, 20.0, 46)])
    with GraspClient(shared_server.address) as client:
        observed = client.evaluate(paper_batch(model="MODEL_VIRTUAL_FINGER", gripForceN=5.0,
                                               postureMode="POSTURE_MODE_PER_CONDITION")).forces
        real = paper_batch()
        for c, f in zip(real["conditions"], observed):
            c["observed"] = {"forcesN": [{"x": float(v[0]), "y": float(v[1]), "z": float(v[2])} for v in f]}
        real = client.evaluate(real)
    settings = {"made up": wide, "Kb, gravity (against the stand-in)": real}
    fig, ax = plots.plt.subplots()
    containers = plots.plot_error_bars(ax, settings, per_finger=True)
    summaries = [wide, real.summary]
    for group, bars in zip(["overall"] + list(plots.FINGERS), containers):
        segments = bars.errorbar.lines[2][0].get_segments()
        assert len(segments) == 2
        for seg, s in zip(segments, summaries):
            a = s.overall if group == "overall" else s.per_finger[plots.FINGERS.index(group)]
            mean, sd = math.degrees(a.mean_rad), math.degrees(a.sd_rad)
            low, high = sorted(seg[:, 1])
            assert low >= 0.0
            assert low == pytest.approx(max(0.0, mean - sd), abs=1e-9)
            assert high == pytest.approx(min(180.0, mean + sd), abs=1e-9)
    assert ax.get_ylim()[0] == 0.0
    assert ax.get_legend() is not None
    counts = sorted(int(t.get_text()) for t in ax.texts if t.get_gid() == "n")
    expected = sorted(a.count for s in summaries for a in [s.overall] + list(s.per_finger))
    assert counts == expected
    # The made-up middle finger's 20 +- 25 deg would reach -5 deg unclipped.
    assert any(max(0.0, 20.0 - 25.0) == pytest.approx(sorted(seg[:, 1])[0])
               for seg in containers[2].errorbar.lines[2][0].get_segments())
    plots.plt.close(fig)


def test_prediction_figure_has_the_three_views(shared_server, tmp_path):
    """One prediction: top, side and 3D views and the force triangle, the setting in the title."""
    batch = load_batch(paper_batch(postureMode="POSTURE_MODE_PER_CONDITION", gripForceN=5.0,
                                   includeJointPositions=True))
    with GraspClient(shared_server.address) as client:
        prediction = client.evaluate(batch).results[0].prediction
    assert prediction.joint_positions is not None
    fig = plots.prediction_figure(batch.conditions[0].condition.contacts, prediction, setting=batch.options)
    assert len(fig.axes) == 4 and sum(1 for ax in fig.axes if ax.name == "3d") == 1
    for ax in fig.axes[:2]:
        assert_arrows_inside(ax)
        scale_bar(ax)
    assert "gravity (2 N)" in fig._suptitle.get_text() and "grip 5 N" in fig._suptitle.get_text()
    plots.save(fig, str(tmp_path / "one.png"))
    assert_image(tmp_path / "one.png")
