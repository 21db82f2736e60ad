"""Scaling with the mesh: rotorlib's cost per DOF per HHT step and per Campbell speed.

    .venv/bin/python benchmarks/bench_scaling.py [--quick] [--elements 10 40 160 640] [--steps N]

The rotor is ROSS's rotor_example (benchmarks/ross_rotors/ross_rotor_example.toml: 1.5 m steel
shaft, disks at z = 0.5 and 1.0 m, bearings at the ends) meshed with 10, 40, 160 and 640 elements
(three 0.5 m segments, disks and bearings at the matching nodes), with a linear motor on node 0
(rotorlib's non-ideal source; 20 N m stall torque, 3000 rpm no-load speed) and the file's unbalance.
HHT with a fixed dt = 1e-4 s from 1000 rpm, saving every 10th step; Campbell at 5 speeds, 6 modes.
The band width (kl = 11) does not change with the mesh, so an O(n) banded step should cost the
same per DOF: target < 1.5x growth from 10 to 640 elements.
"""

from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from run import pin_threads  # noqa: E402

THREADS = pin_threads()

import argparse  # noqa: E402
import copy  # noqa: E402
import json  # noqa: E402
import tomllib  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
DT = 1e-4


def meshed(n_elements: int) -> dict:
    """ross_rotor_example as a rotor-file dict with n_elements shaft elements (and a motor)."""
    base = tomllib.loads((HERE / "ross_rotors" / "ross_rotor_example.toml").read_text())
    d = copy.deepcopy(base)
    seg = base["segment"][0]
    q, r = divmod(n_elements, 3)
    per = [q, q + 1, q] if r == 1 else [q + 1, q, q + 1] if r == 2 else [q, q, q]   # symmetric
    d["segment"] = [dict(seg, length=0.5, elements=k) for k in per]
    nodes = {0: 0, 2: per[0], 4: per[0] + per[1], 6: sum(per)}       # ROSS node -> new node
    for item in d.get("disk", []) + d.get("bearing", []) + d.get("unbalance", []):
        item["node"] = nodes[item["node"]]
    d["name"] = f"ross_rotor_example_{n_elements}el"
    d["motor"] = dict(node=0, inertia=0.01, characteristic="linear", stall_torque=20.0, no_load_speed_rpm=3000.0)
    return d


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--elements", type=int, nargs="+", default=[10, 40, 160, 640])
    p.add_argument("--steps", type=int, default=None, help="HHT steps per run (default 500; --quick 100)")
    p.add_argument("--repeat", type=int, default=None, help="timed runs (default 3; --quick 2)")
    args = p.parse_args(argv)
    from run import median, repeat, save, table
    import xarray as xr

    import rotorlib as rl

    steps = args.steps or (100 if args.quick else 500)
    nrep = args.repeat or (2 if args.quick else 3)
    speeds = np.linspace(0.0, 6000.0, 5)
    recs, failures = [], []
    for ne in args.elements:
        rotor = rl.rotor_from_dict(meshed(ne), source=f"<ross_rotor_example, {ne} elements>")
        kw = dict(method=rl.HHT(dt=DT), save_dt=10 * DT, initial_speed_rpm=1000.0, progress=False)
        rl.run_up(rotor, 20 * DT, **kw)                                       # warm-up
        walls, cpus, ds = repeat(lambda: rl.run_up(rotor, steps * DT, **kw), nrep)
        loops = [ds.attrs["wall_time_s"]]
        for _ in range(nrep - 1):
            loops.append(rl.run_up(rotor, steps * DT, **kw).attrs["wall_time_s"])
        n = rotor.n_dof
        try:
            rl.campbell(rotor, speeds[:2], 6)
            cw, ccpu, _ = repeat(lambda: rl.campbell(rotor, speeds, 6), nrep)
        except Exception as exc:   # report it, keep the step numbers
            cw, ccpu = [float("nan")], [float("nan")]
            failures.append(f"campbell on {ne} elements ({rotor.n_dof} DOF) failed: {type(exc).__name__}: "
                            f"{str(exc)[:120]}")
            print("  " + failures[-1], flush=True)
        recs.append(dict(elements=ne, ndof=n, loop_ns=median(loops) / steps / n * 1e9,
                         call_ns=median(walls) / steps / n * 1e9, cpu_ns=median(cpus) / steps / n * 1e9,
                         iters=ds.attrs["newton_iterations"] / ds.attrs["steps"],
                         campbell_ms=median(cw) / speeds.size * 1e3, campbell_cpu_ms=median(ccpu) / speeds.size * 1e3))
        print(f"  {ne} elements: {recs[-1]['loop_ns']:.0f} ns/DOF/step, campbell {recs[-1]['campbell_ms']:.1f} ms/speed",
              flush=True)
    r0 = recs[0]
    rows = [[r["elements"], r["ndof"], r["iters"], r["loop_ns"], r["loop_ns"] / r0["loop_ns"], r["call_ns"], r["cpu_ns"],
             r["campbell_ms"], r["campbell_ms"] / r["ndof"] * 1e3, r["campbell_ms"] / r0["campbell_ms"]] for r in recs]
    growth = recs[-1]["loop_ns"] / r0["loop_ns"]
    table("Scaling with the mesh: ross_rotor_example with a motor, HHT dt 1e-4 s, Campbell 5 speeds x 6 modes",
          ["elements", "DOF", "it/step", "ns/DOF/step", "x first", "call ns", "cpu ns", "campbell ms/speed",
           "us/DOF/speed", "x first"], rows,
          [f"medians of {nrep} runs of {steps} steps; ns/DOF/step from the kernel loop (attrs wall_time_s), "
           "'call' the whole run_up, 'cpu' its thread CPU time",
           f"target: per-DOF-per-step cost grows < 1.5x from {args.elements[0]} to {args.elements[-1]} elements: "
           f"{growth:.2f}x -> {'met' if growth < 1.5 else 'MISSED'}", f"threads: {THREADS}", *failures])
    ds_out = xr.Dataset({k: ("elements", [r[k] for r in recs]) for k in recs[0] if k != "elements"},
                        coords={"elements": [r["elements"] for r in recs]})
    ds_out.attrs.update(title="rotorlib scaling with the mesh", dt=DT, steps=steps, threads=THREADS, growth=growth,
                        parameters=json.dumps({"elements": args.elements, "steps": steps, "repeat": nrep}))
    save(ds_out, "scaling")
    return 0


if __name__ == "__main__":
    sys.exit(main())
