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
t_spec = spec.time.values
speed_spec = np.interp(t_spec, runup.time.values, runup.speed_rpm.values)
near = np.abs(speed_spec / critical_speed_rpm - 1.0) <= crossing_band
# where the study places each line: fu and 2fu throughout, fu ± fb1 at and after the 2nd critical
# crossing (fb1 is the bending frequency *at* that speed), 4fu only while crossing it
after = (speed_spec >= critical_speed_rpm * (1 - crossing_band)) & (speed_spec <= critical_speed_rpm * 1.25)
settled = t_spec > t_spec[0] + 2.0          # past the start transient and the 1st critical speed
presence = {}
for name in tracks.component.values:
    p = tracks.present.sel(component=name).values.astype(bool)
    frac = lambda mask: float(p[mask].mean()) if mask.any() else float("nan")  # noqa: E731
    presence[str(name)] = {"all": frac(settled), "near_2nd_critical": frac(near), "elsewhere": frac(settled & ~near),
                           "at_and_after_2nd_critical": frac(after)}
    print(f"{name:>7}: present in {100 * presence[str(name)]['all']:5.1f} % of windows after the start; "
          f"{100 * presence[str(name)]['near_2nd_critical']:5.1f} % within ±{100 * crossing_band:.0f} % of the 2nd "
          f"critical, {100 * presence[str(name)]['elsewhere']:5.1f} % elsewhere; "
          f"{100 * presence[str(name)]['at_and_after_2nd_critical']:5.1f} % from it to +25 %")

# %% [markdown]
# The study's claims, checked against the tracked lines (a line counts as shown where it stands
# 10 dB above the local noise floor in at least half of the windows of its speed range). A claim
# this simulation does not reproduce is printed as NOT shown; the project notes say why.

# %%
claims = {"fu": ("all", 0.5), "2fu": ("all", 0.5), "4fu while crossing": ("near_2nd_critical", 0.5),
          "fu-fb1": ("at_and_after_2nd_critical", 0.5), "fu+fb1": ("at_and_after_2nd_critical", 0.5)}
verdict = {}
for claim, (where, need) in claims.items():
    name = claim.split()[0]
    shown = bool(presence[name][where] >= need)
    verdict[claim] = shown
    print(f"{claim:>20}: {'shown' if shown else 'NOT shown'} ({100 * presence[name][where]:.0f} % of the windows)")
if presence["4fu"]["near_2nd_critical"] > 0.5 and presence["4fu"]["elsewhere"] > 0.5:
    print("4fu is also present away from the 2nd critical speed: not only while crossing it")
if not near.any():
    print(f"the run-up never comes within ±{100 * crossing_band:.0f} % of {critical_speed_rpm:.0f} rpm: "
          "the claims at the crossing cannot be judged")

# %% [markdown]
# Reading the verdicts for `data/rotors/paper.toml` (physics.md §3). fu ± fb1 is the beat of the
# free lateral whirl at fb1 (the forward branch of the 1st mode, 154 Hz at the 2nd critical speed)
# with the unbalance phase: a *forward* free whirl gives |fu − fb1|, a *backward* one fu + fb1, an
# elliptical one both. This rotor's bearings are isotropic (kyy = kxx), so the free whirl left by the
# passage is circular and forward: fu − fb1 stands out at and after the 2nd critical crossing, and
# fu + fb1 is not shown there: it needs a backward or elliptical free whirl (anisotropic supports),
# which the study's rotor, showing both, presumably has and this one does not.
# 4fu, the third-order cascade ∝ unbalance⁴, rises above the floor only while the lateral amplitude is
# large, i.e. while the rotor dwells at the 2nd critical speed (the Sommerfeld effect), as reported.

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
                 presence=str(presence), verdict=str(verdict), parameters=str(dict(window_s=window_s, overlap=overlap,
                                                             max_frequency_hz=max_frequency_hz, fb1_hz=fb1_hz)))
rl.save(out, rl.project.resultsdir(f"{output}.nc"), overwrite=True)
