# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python (rotorlib)
#     language: python
#     name: rotorlib
# ---

# %% [markdown]
# # Figure 3 — spectrogram of the torsional deformation of the soft element
#
# The torsion of the elastic coupling during the non-ideal run-up of `02_runup`. The reference
# study reports lines at fu (running frequency), 2fu, fu − fb1 and fu + fb1 (fb1 = 154 Hz, the
# bending natural frequency at the 2nd critical speed), and 4fu only while crossing the 2nd
# critical speed. The predicted lines are overlaid; the tracked amplitudes say, against the
# local noise floor, which of them this simulation shows.

# %% tags=["parameters"]
runup_dataset = "runup.nc"  # in the results folder, written by 02_runup
element = -1                # -1: the first coupling element of the rotor
twist = "corrected"         # "corrected" (Cardan-corrected twist) or "plain" (θz difference)
window_s = 0.05             # s
overlap = 0.9
max_frequency_hz = 1500.0
fb1_hz = 154.0
critical_speed_rpm = 20388.0
crossing_band = 0.03
output = "spectrogram"

# %%
import matplotlib.pyplot as plt
import numpy as np

import rotorlib as rl
from rotorlib.plot import plot_components, plot_spectrogram

runup = rl.open(rl.project.resultsdir(runup_dataset))
kinds = list(runup.element_kind.values)
if element < 0:
    element = kinds.index("coupling") if "coupling" in kinds else 0
signal = (runup.torsion_corrected if twist == "corrected" else runup.torsion).sel(element=element)
fu = (runup.speed_rpm / 60.0).rename("running_frequency_hz")
lines = {"fu": 1, "2fu": 2, "4fu": 4, "fu-fb1": (1, -fb1_hz), "fu+fb1": (1, fb1_hz)}
print(f"element {element} ({kinds[element] if kinds else '-'}), {runup.sizes['time']} samples, "
      f"twist definition: {signal.attrs.get('definition')}")

# %%
spec = rl.spectrogram(signal, window_s=window_s, overlap=overlap, max_frequency_hz=max_frequency_hz)
tracks = rl.track_components(spec, fu, lines=lines)
crossing = rl.crossing_summary(runup, critical_speed_rpm, node=int(runup.node.values[0]), band=crossing_band)
t_fu = np.interp(spec.time.values, runup.time.values, fu.values)
near = np.abs(t_fu * 60.0 / critical_speed_rpm - 1.0) <= crossing_band
presence = {}
for name in tracks.component.values:
    p = tracks.present.sel(component=name).values.astype(bool)
    presence[str(name)] = (float(p.mean()), float(p[near].mean()) if near.any() else float("nan"),
                           float(p[~near].mean()) if (~near).any() else float("nan"))
    print(f"{name:>7}: present in {100 * presence[str(name)][0]:5.1f} % of windows; "
          f"{100 * presence[str(name)][1]:5.1f} % near the 2nd critical, {100 * presence[str(name)][2]:5.1f} % elsewhere")

# %% [markdown]
# The lines the study reports and this simulation does not show (present in no window) are listed
# below; the closing note of the project explains why where it is known.

# %%
missing = [name for name, (p, _, _) in presence.items() if p == 0.0]
print("not shown by this simulation:", ", ".join(missing) if missing else "none")
if not near.any():
    print(f"the run-up never comes within ±{100 * crossing_band:.0f} % of {critical_speed_rpm:.0f} rpm: "
          "4fu at the crossing cannot be judged")

# %%
fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 8), constrained_layout=True)
plot_spectrogram(spec, ax1, running_frequency_hz=fu, lines=lines, max_frequency_hz=max_frequency_hz)
ax1.set_title(f"torsion of element {element} ({twist} twist) during the run-up")
plot_components(tracks, ax2)
rl.project.savefig(fig, "spectrogram")

# %%
out = spec.copy()
for name in ("power", "amplitude", "noise_floor", "present", "frequency_hz"):
    if name in tracks:
        out[f"line_{name}" if name != "frequency_hz" else "line_frequency_hz"] = tracks[name].rename(
            {"time": "time"})
out.attrs.update(runup_dataset=runup_dataset, element=int(element), twist=twist,
                 presence=str(presence), parameters=str(dict(window_s=window_s, overlap=overlap,
                                                             max_frequency_hz=max_frequency_hz, fb1_hz=fb1_hz)))
rl.save(out, rl.project.resultsdir(f"{output}.nc"), overwrite=True)
