"""Figures in the style of the paper, with matplotlib, to PNG or SVG (by the file's extension).

All plots are top views of the object frame's x-y plane (the contact plane is horizontal in the
paper's experiment), in millimetres.

Importing it leaves matplotlib's backend as it is (a notebook's inline one, a GUI, or Agg where
there is no display): the figures are returned to show or save; the command line chooses Agg.
"""
import math
from typing import Dict, Optional

import matplotlib.pyplot as plt
import numpy as np

from .results import FocusMap, Prediction

FINGERS = ("thumb", "index", "middle")
COLOURS = ("tab:red", "tab:blue", "tab:green")
SURFACE_MM = 14.0


def _contact_xy(contacts):
    """(3, 2) positions in mm and (3, 2) in-plane unit normals of Contact messages."""
    p = np.array([[c.position_m.x, c.position_m.y] for c in contacts]) * 1e3
    n = np.array([[c.normal.x, c.normal.y] for c in contacts])
    norms = np.linalg.norm(n, axis=1, keepdims=True)
    return p, np.divide(n, norms, out=np.zeros_like(n), where=norms > 0)


def draw_surfaces(ax, contacts):
    """The contact surfaces as short thick lines through the contacts, across their normals."""
    p, n = _contact_xy(contacts)
    for i in range(3):
        t = np.array([-n[i, 1], n[i, 0]]) * SURFACE_MM / 2
        ax.plot([p[i, 0] - t[0], p[i, 0] + t[0]], [p[i, 1] - t[1], p[i, 1] + t[1]], color="black",
                linewidth=4, solid_capstyle="butt")


def plot_prediction(ax, contacts, prediction: Prediction, observed: Optional[np.ndarray] = None,
                    title: Optional[str] = None, scale_mm_per_n: Optional[float] = None):
    """Forces (arrows from the contacts), their lines of action, the focus (square) and the contact
    surfaces; observed forces (N, (3, 3)) dashed when given."""
    p, _ = _contact_xy(contacts)
    F = prediction.forces[:, :2]
    largest = max(float(np.max(np.linalg.norm(F, axis=1))), 1e-12)
    scale = scale_mm_per_n or 25.0 / largest
    draw_surfaces(ax, contacts)
    for i in range(3):
        ax.annotate("", xy=p[i] + scale * F[i], xytext=p[i],
                    arrowprops=dict(arrowstyle="->", color=COLOURS[i], linewidth=1.5))
        if prediction.focus is not None:
            f = prediction.focus[:2] * 1e3
            ax.plot([p[i, 0], f[0]], [p[i, 1], f[1]], color=COLOURS[i], linewidth=0.6, linestyle=":")
        if observed is not None and np.all(np.isfinite(observed[i])):
            ax.annotate("", xy=p[i] + scale * observed[i, :2], xytext=p[i],
                        arrowprops=dict(arrowstyle="->", color=COLOURS[i], linestyle="--", alpha=0.6))
        ax.text(p[i, 0], p[i, 1] - 6, FINGERS[i], ha="center", va="top", fontsize=7)
    if prediction.focus is not None:
        f = prediction.focus[:2] * 1e3
        ax.plot(f[0], f[1], marker="s", color="black", markersize=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title or f"grip {prediction.grip_force:.2f} N, {'stable' if prediction.stable else 'unstable'}",
                 fontsize=8)


def plot_force_triangle(ax, prediction: Prediction):
    """The internal forces drawn tip to tail: the force triangle, its perimeter the grip force."""
    F = prediction.internal_forces[:, :2]
    start = np.zeros(2)
    for i in range(3):
        end = start + F[i]
        ax.annotate("", xy=end, xytext=start, arrowprops=dict(arrowstyle="->", color=COLOURS[i]))
        start = end
    points = np.cumsum(np.vstack([np.zeros(2), F]), axis=0)
    span = max(float(np.ptp(points[:, 0])), float(np.ptp(points[:, 1])), 1e-9)
    ax.set_xlim(points[:, 0].min() - 0.1 * span, points[:, 0].min() + 1.1 * span)
    ax.set_ylim(points[:, 1].min() - 0.1 * span, points[:, 1].min() + 1.1 * span)
    ax.set_aspect("equal")
    ax.set_xlabel("Fx (N)")
    ax.set_ylabel("Fy (N)")
    ax.set_title(f"force triangle, perimeter {prediction.grip_force:.2f} N", fontsize=8)


def prediction_figure(contacts, prediction: Prediction, observed=None, title=None):
    """A figure with the forces above and the force triangle below."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(4, 7), gridspec_kw={"height_ratios": [3, 2]})
    plot_prediction(top, contacts, prediction, observed, title)
    plot_force_triangle(bottom, prediction)
    fig.tight_layout()
    return fig


def plot_valid_focus_map(ax, focus_map: FocusMap, contacts=None, title: Optional[str] = None):
    """The valid-focus map (Fig. 3): dark grey both constraints, medium grey friction only, light
    grey unilateral only, white neither; in the contact plane's coordinates around its centroid."""
    shades = {FocusMap.BOTH: 0.35, FocusMap.FRICTION_ONLY: 0.6, FocusMap.UNILATERAL_ONLY: 0.85,
              FocusMap.NEITHER: 1.0}
    image = np.vectorize(lambda c: shades.get(int(c), 1.0))(focus_map.cells)
    u, v = focus_map.u * 1e3, focus_map.v * 1e3
    du = (u[1] - u[0]) if len(u) > 1 else 1.0
    dv = (v[1] - v[0]) if len(v) > 1 else 1.0
    ax.imshow(image, origin="lower", cmap="gray", vmin=0, vmax=1, interpolation="nearest",
              extent=[u[0] - du / 2, u[-1] + du / 2, v[0] - dv / 2, v[-1] + dv / 2])
    if contacts is not None:
        p, n = _contact_xy(contacts)
        origin_xy = focus_map.origin[:2] * 1e3
        axes = np.array([focus_map.x_axis[:2], focus_map.y_axis[:2]])
        for i in range(3):
            q = axes @ (p[i] - origin_xy)
            m = axes @ n[i]
            t = np.array([-m[1], m[0]]) * SURFACE_MM / 2
            ax.plot([q[0] - t[0], q[0] + t[0]], [q[1] - t[1], q[1] + t[1]], color="black", linewidth=4)
    ax.set_aspect("equal")
    ax.set_xlabel("x in the contact plane (mm)")
    ax.set_ylabel("y in the contact plane (mm)")
    if title:
        ax.set_title(title, fontsize=8)


def plot_error_bars(ax, settings: Dict[str, object], per_finger: bool = False):
    """Mean and SD of the angular error (degrees) per setting (Fig. 11). settings maps a label to a
    BatchSummary (or a BatchResult); per_finger adds thumb, index and middle bars."""
    labels = list(settings)
    summaries = [getattr(s, "summary", s) for s in settings.values()]
    groups = ["overall"] + (list(FINGERS) if per_finger else [])
    width = 0.8 / len(groups)
    x = np.arange(len(labels))
    for k, group in enumerate(groups):
        stats = [s.overall if group == "overall" else s.per_finger[FINGERS.index(group)] for s in summaries]
        # Unset (no errors to summarise): no bar, rather than a bar at a perfect 0.
        means = [math.degrees(a.mean_rad) if a.HasField("mean_rad") else np.nan for a in stats]
        sds = [math.degrees(a.sd_rad) if a.HasField("sd_rad") else np.nan for a in stats]
        ax.bar(x + (k - (len(groups) - 1) / 2) * width, means, width, yerr=sds, capsize=3,
               label=group, color="0.3" if group == "overall" else COLOURS[FINGERS.index(group)])
    ax.set_xticks(x)
    ax.set_xticklabels(labels, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("angular error (deg)")
    if per_finger:
        ax.legend(fontsize=7)


def save(fig, path: str):
    """Writes the figure to PNG or SVG, by the extension of `path`."""
    if not path.lower().endswith((".png", ".svg")):
        raise ValueError(f"{path}: write .png or .svg")
    fig.savefig(path, dpi=150)
    plt.close(fig)


def batch_overview(batch_request, result, columns: int = 4, limit: int = 16):
    """A grid of prediction panels for the first `limit` solved conditions of a batch."""
    solved = [(c, r) for c, r in zip(batch_request.conditions, result.results) if r.ok][:limit]
    rows = max(1, math.ceil(len(solved) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(3 * columns, 3 * rows), squeeze=False)
    for ax in axes.flat:
        ax.set_visible(False)
    for ax, (c, r) in zip(axes.flat, solved):
        ax.set_visible(True)
        observed = None
        if c.HasField("observed"):
            observed = np.array([[f.x, f.y, f.z] for f in c.observed.forces_n])
        plot_prediction(ax, c.condition.contacts, r.prediction, observed, title=r.id)
    fig.tight_layout()
    return fig


__all__ = ["plot_prediction", "plot_force_triangle", "prediction_figure", "plot_valid_focus_map",
           "plot_error_bars", "batch_overview", "save", "draw_surfaces"]
