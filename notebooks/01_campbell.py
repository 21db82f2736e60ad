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
# # Figure 1 — Campbell diagram of the reference study's rotor
#
# Damped natural frequencies of the linear model M q̈ + (C + Ω G) q̇ + K q = 0 against the spin
# speed, modes tracked from speed to speed (forward whirl solid, backward dashed, torsional and
# axial modes dotted), with the 1X and 2X excitation lines and the 1X critical speeds.
#
# The rotor `data/rotors/paper.toml` was designed for the study's published numbers (its
# dimensions are not published; the file's header says how the values were fitted with
# `rl.fit_rotor`). Found: forward lateral 1X critical speeds **Ωcr1 = 2 038.0 rpm** and
# **Ωcr2 = 20 388.0 rpm** (study: 2 038 and 20 388 rpm), no other forward lateral 1X critical
# speed below 45 000 rpm, and the first forward lateral mode at Ωcr2 **fb1 = 154.0 Hz**
# (study: 154 Hz). The cells below recompute and print these numbers.

# %% tags=["parameters"]
rotor_file = "data/rotors/paper.toml"
speed_min_rpm = 0.0
speed_max_rpm = 45000.0
n_speeds = 91
n_modes = 8

# %%
import matplotlib.pyplot as plt
import numpy as np

import rotorlib as rl
from rotorlib.plot.campbell import plot_campbell
from rotorlib.plot.modes import plot_mode_shape

rotor = rl.load_rotor(rl.project.projectdir(rotor_file))
speeds = np.linspace(speed_min_rpm, speed_max_rpm, n_speeds)
camp = rl.campbell(rotor, speeds, n_modes=n_modes)
crit = rl.critical_speeds(rotor, (speed_min_rpm, speed_max_rpm), harmonic=1, n_modes=n_modes, n_speeds=n_speeds)
print(f"{rotor.name}: {rotor.n_nodes} nodes, {rotor.n_dof} DOF; {camp.attrs['method']}")
for i in range(crit.sizes["critical"]):
    c = crit.isel(critical=i)
    print(f"  1X critical {float(c.speed_rpm):9.1f} rpm  {float(c.frequency_hz):7.2f} Hz  "
          f"{str(c.whirl.values):8s} {str(c.kind.values):9s} mode {int(c.mode)}  "
          f"damping ratio {float(c.damping_ratio):.4f}")

# %%
fwd = np.flatnonzero((crit.whirl.values == "forward") & (crit.kind.values == "lateral"))
forward = crit.isel(critical=fwd)
print("forward lateral 1X critical speeds [rpm]:", np.round(forward.speed_rpm.values, 1))
fb1 = float("nan")
if forward.sizes["critical"] >= 2:
    at_cr2 = rl.campbell(rotor, [float(forward.speed_rpm[1])], n_modes=n_modes).isel(speed_rpm=0)
    lateral_fwd = (at_cr2.whirl.values == "forward") & (at_cr2.kind.values == "lateral")
    fb1 = float(np.min(at_cr2.frequency_hz.values[lateral_fwd]))
    print(f"fb1 = {fb1:.2f} Hz (first forward lateral mode at Ωcr2 = {float(forward.speed_rpm[1]):.1f} rpm)")

# %%
fig, ax = plt.subplots(figsize=(10.0, 6.0), layout="constrained")
plot_campbell(camp, ax, harmonics=(1, 2), critical=forward, max_frequency_hz=900.0)
ax.set_title(f"Campbell diagram of '{rotor.name}': Ωcr1 = {float(forward.speed_rpm[0]):.0f} rpm, "
             f"Ωcr2 = {float(forward.speed_rpm[-1]):.0f} rpm, fb1 = {fb1:.0f} Hz" if forward.sizes["critical"] >= 2
             else f"Campbell diagram of '{rotor.name}'")
rl.project.savefig(fig, "campbell")

# %%
if forward.sizes["critical"] >= 2:
    shapes = rl.mode_shapes(rotor, float(forward.speed_rpm[1]), n_modes=n_modes)
    lateral = [int(m) for m in shapes.mode.values
               if str(shapes.kind.sel(mode=m).values) == "lateral"
               and str(shapes.whirl.sel(mode=m).values) == "forward"][:2]
    fig2, axes = plt.subplots(len(lateral), 1, figsize=(8.0, 3.0 * len(lateral)), layout="constrained",
                              squeeze=False)
    for a, m in zip(axes[:, 0], lateral):
        plot_mode_shape(shapes, m, a)
    rl.project.savefig(fig2, "campbell_modes")

# %%
camp.attrs["fb1_hz"] = fb1
camp.attrs["critical_speeds_forward_rpm"] = ", ".join(f"{s:.1f}" for s in forward.speed_rpm.values)
rl.save(camp, rl.project.resultsdir("campbell.nc"), overwrite=True)
rl.save(crit, rl.project.resultsdir("critical_speeds.nc"), overwrite=True)
