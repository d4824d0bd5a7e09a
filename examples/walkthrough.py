# %% [markdown]
# # A walkthrough of grasp: the paper's experiment from predictions to a fitted K
#
# A cell-structured script (`# %%` cells: Jupyter with jupytext, VS Code and Spyder open it as a
# notebook; `python3 examples/walkthrough.py` runs it whole). It loads the paper's experiment
# (a reconstruction of its 47 configurations, data/paper-experiment.json), predicts one grasp,
# scores the minimum-torque model against observations, draws the paper's figures, fits K, and
# writes the results as CSV.
#
# The measured forces of the paper are not public: the "observations" here are the
# virtual-finger model's predictions, a STAND-IN, labelled so on every figure and in the output.
#
# It runs in process (`grasp_client.LocalEngine`, no server) or against a server: set
# `GRASP_ADDRESS=host:port`. `GRASP_WALKTHROUGH_OUT` is where it writes (default: a temporary
# folder).

# %%
import json
import os
import pathlib
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")  # files, not windows: remove this line in a notebook
import matplotlib.pyplot as plt
import numpy as np

HERE = pathlib.Path(__file__).resolve().parent if "__file__" in globals() else pathlib.Path.cwd()
ROOT = HERE.parent  # the clone, for data/
try:
    import grasp_client  # the installed package (pip install ./client/python), when there is one
except ImportError:
    sys.path.insert(0, str(ROOT / "client" / "python"))  # else the clone's
    import grasp_client
from grasp_client import plots

print("grasp_client from", pathlib.Path(grasp_client.__file__).resolve().parent)

OUT = pathlib.Path(os.environ.get("GRASP_WALKTHROUGH_OUT") or tempfile.mkdtemp(prefix="grasp-walkthrough-"))
OUT.mkdir(parents=True, exist_ok=True)
ADDRESS = os.environ.get("GRASP_ADDRESS")
engine = grasp_client.GraspClient(ADDRESS) if ADDRESS else grasp_client.LocalEngine()
print("engine:", f"grasp-server at {ADDRESS}" if ADDRESS else "LocalEngine (in process)")

# %% [markdown]
# ## The experiment
# 47 conditions: the object's contact surfaces at the paper's layouts; the options say the
# weights (Kh), gravity on a 2 N object and the grip force held at 5 N.

# %%
experiment = json.loads((ROOT / "data" / "paper-experiment.json").read_text())
experiment["options"] = {"weights": {"preset": "WEIGHT_PRESET_KH"}, "gravity": True, "objectWeightN": 2.0,
                         "gripForceN": 5.0}
print(len(experiment["conditions"]), "conditions, first:", experiment["conditions"][0]["id"])

# %% [markdown]
# ## One grasp
# The first condition with the batch's options: the forces at the three fingertips (N, object
# frame), the grip force, the focus and whether every force keeps inside its friction cone.

# %%
first = engine.predict(experiment["conditions"][0]["condition"], options=experiment["options"])
for name, force in zip(("thumb", "index", "middle"), first.forces):
    print(f"{name:>6}: ({force[0]:+.3f}, {force[1]:+.3f}, {force[2]:+.3f}) N")
print(f"grip force {first.grip_force:.3f} N, stable: {first.stable}")

# %% [markdown]
# ## Observations (a stand-in) and the model's error
# The virtual-finger model's forces stand in for the observations; the minimum-torque model with
# Kh is then scored by the angle between its forces and them, per finger.

# %%
stand_in_batch = dict(experiment, options=dict(experiment["options"], model="MODEL_VIRTUAL_FINGER"))
observed = engine.evaluate(stand_in_batch).forces
for condition, forces in zip(experiment["conditions"], observed):
    condition["observed"] = {"forcesN": [dict(zip("xyz", map(float, f))) for f in forces]}
kh = engine.evaluate(experiment)
overall = kh.summary.overall
print(f"Kh against the stand-in: mean angular error {np.degrees(overall.mean_rad):.2f} deg "
      f"(sd {np.degrees(overall.sd_rad):.2f}, n = {overall.count})")

# %% [markdown]
# ## The paper's figures
# One condition's forces beside the stand-in (Fig. 8's style) and the first 16 conditions at a
# glance.

# %%
contacts = grasp_client.batch.load_batch(experiment).conditions[0].condition.contacts
fig = plots.prediction_figure(contacts, kh.results[0].prediction, observed=observed[0],
                              title=f"{kh.ids[0]}: minimum torque (Kh) against the stand-in")
plots.save(fig, str(OUT / "one-condition.png"))
fig = plots.batch_overview(grasp_client.batch.load_batch(experiment), kh)
plots.save(fig, str(OUT / "overview.png"))
plt.close("all")

# %% [markdown]
# ## Fitting K
# The index finger's four weights fitted to the stand-in (the others stay at Kh), from the three
# standard starts, with a small budget so that the walkthrough stays quick.

# %%
fit = engine.fit_weights(experiment, free_joints=[4, 5, 6, 7], max_evaluations_per_start=150)
print("fitted weights:", np.round(fit.weights, 3))
print(f"mean error {np.degrees(fit.mean_error):.2f} deg after the fit "
      f"(Kh: {np.degrees(overall.mean_rad):.2f} deg)")

# %% [markdown]
# ## Results as CSV
# A row per condition (docs/output-formats.md), with the fitted K's predictions.

# %%
experiment["options"]["weights"] = grasp_client.custom_weights(fit.weights)
fitted = engine.evaluate(experiment)
fitted.to_csv(str(OUT / "fitted.csv"))
summary = {"first_forces_n": first.forces.tolist(), "kh_mean_error_rad": overall.mean_rad,
           "fit_weights": fit.weights.tolist(), "fit_mean_error_rad": fit.mean_error,
           "fitted_mean_error_rad": fitted.summary.overall.mean_rad,
           "observations": "stand-in: the virtual-finger model, not measurements"}
(OUT / "summary.json").write_text(json.dumps(summary, indent=1))
print("wrote", ", ".join(sorted(p.name for p in OUT.iterdir())), "to", OUT)
