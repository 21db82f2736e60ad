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
# # Figure 2 — run-up through the critical speeds: non-ideal against ideal source
#
# The rotor of `rotor_file` is driven by a linear motor, T(Ω) = T0 (1 − Ω/Ω0): the speed is an
# unknown of the model, so near a critical speed the motor's power can go into the lateral
# vibration instead of the speed (the Sommerfeld effect). The same rotor driven by an ideal
# source (a prescribed speed ramp to the same final speed in the same time) is the comparison
# of the reference study.

# %% tags=["parameters"]
rotor_file = "data/rotors/paper.toml"
stall_torque = 0.0          # N m; 0 keeps the rotor file's value
no_load_speed_rpm = 0.0     # rpm; 0 keeps the rotor file's value
t_end = 25.0                # s
method = "HHT"              # "HHT" or "RK45"
alpha = -0.05               # HHT numerical damping
dt = 0.0                    # s; 0 lets HHT choose: 20 steps per period of max_frequency_hz
max_frequency_hz = 1500.0   # Hz; highest frequency to resolve (4fu at the 2nd critical is 1 360 Hz)
rtol = 1e-7                 # RK45
save_dt = 2.5e-4            # s; Nyquist 2 kHz
critical_speeds_rpm = [2038.0, 20388.0]
crossing_band = 0.03        # fraction of the critical speed defining the crossing window
output = "runup"            # results/<output>.nc and results/<output>_ideal.nc

# %%
import dataclasses

import matplotlib.pyplot as plt
import numpy as np

import rotorlib as rl
from rotorlib.plot import plot_lateral_amplitude, plot_speed_time

rotor = rl.load_rotor(rl.project.projectdir(rotor_file))
motor = rotor.motor
if stall_torque > 0:
    motor = dataclasses.replace(motor, stall_torque=stall_torque)
if no_load_speed_rpm > 0:
    motor = rl.Motor.linear(motor.node, motor.stall_torque, no_load_speed_rpm, motor.inertia)
rotor = rotor.replace(motor=motor)
solver = (rl.HHT(alpha=alpha, dt=dt or None, max_frequency_hz=max_frequency_hz or None) if method == "HHT"
          else rl.RK45(rtol=rtol))
disk_node = rotor.disks[0].node
couplings = rotor.element_index("coupling")
coupling_element = couplings[0] if couplings else None
print(rotor.name, f"{rotor.n_nodes} nodes, {rotor.n_dof} DOF; motor", motor)

# %%
res = rl.run_up(rotor, t_end, method=solver, save_dt=save_dt)
final_rpm = float(res.speed_rpm[-1])
ideal = rl.run_up(rotor, t_end, method=solver, save_dt=save_dt,
                  source=rl.PrescribedSpeed(time=[0.0, t_end], speed_rpm=[0.0, final_rpm]))
print(f"non-ideal: {res.attrs['steps']} steps in {res.attrs['wall_time_s']:.1f} s; "
      f"ideal: {ideal.attrs['wall_time_s']:.1f} s")

# %%
summary = {}
for label, ds in (("non-ideal", res), ("ideal", ideal)):
    summary[label] = [rl.crossing_summary(ds, c, node=disk_node, element=coupling_element, band=crossing_band)
                      for c in critical_speeds_rpm]
    for c, s in zip(critical_speeds_rpm, summary[label]):
        print(f"{label:>9} at {c:>7.0f} rpm: reached={s['reached']}, captured={s['captured']}, "
              f"time in ±{100 * crossing_band:.0f} % = {s['crossing_time_s']:.3f} s")
    amp = rl.lateral_amplitude(ds, disk_node)
    print(f"{label:>9}: peak lateral amplitude at the disk {1e6 * float(amp.max()):.1f} µm, "
          f"energy residual {float(abs(ds.energy_residual).max()):.3g} J of {float(ds.input_work[-1]):.3g} J")
ratio = float(rl.lateral_amplitude(res, disk_node).max() / rl.lateral_amplitude(ideal, disk_node).max())
print(f"peak amplitude non-ideal / ideal = {ratio:.2f}")

# %%
fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True, constrained_layout=True)
plot_speed_time({"non-ideal source (motor)": res, "ideal source (prescribed ramp)": ideal}, ax1,
                critical_speeds_rpm=critical_speeds_rpm)
ax1.set_title(f"{rotor.name}: run-up under T(Ω) = {motor.stall_torque:g} N·m (1 − Ω/Ω0)")
plot_lateral_amplitude({"non-ideal": res, "ideal": ideal}, disk_node, ax2)
rl.project.savefig(fig, "speed_time")

# %%
for ds, suffix in ((res, ""), (ideal, "_ideal")):
    ds.attrs["crossings"] = str(summary["non-ideal" if not suffix else "ideal"])
    ds.attrs["peak_amplitude_ratio_nonideal_to_ideal"] = ratio
    rl.save(ds, rl.project.resultsdir(f"{output}{suffix}.nc"), overwrite=True)
