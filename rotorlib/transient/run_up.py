"""`run_up`: transient response of a rotor whose rotation angle is an unknown (non-ideal source)."""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
import time as _time
import warnings
from dataclasses import asdict
from pathlib import Path
from typing import Optional, Union

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import xarray as xr

from ..checks import warn_aliasing
from ..errors import SolverError
from ..fem import assemble
from ..model import DOFS, RPM, Motor, Rotor
from . import _kernels as K
from .methods import HHT, RK4, RK45, FreeSpin, PrescribedSpeed

_STATUS_TEXT = {
    K.NEWTON_FAILED: "Newton iterations did not converge",
    K.NOT_FINITE: "the solution became NaN or infinite",
    K.SINGULAR: "the iteration matrix became singular",
    K.STEP_TOO_SMALL: "the step size fell below its minimum",
}
_LATERAL = (0, 1, 3, 4)
_ROWS = (1, 3, 7, 9)   # v1, θx1, v2, θx2: where ρJ θ̇x lives
_COLS = (0, 4, 6, 10)  # u1, θy1, u2, θy2: where θy lives

Source = Union[Motor, PrescribedSpeed, FreeSpin, None]
Method = Union[HHT, RK45, RK4]


def gyroscopic_blocks(rotor: Rotor, asm):
    """The trilinear gyroscopic forms as 4×4 blocks: rows, cols, θz index and B of each."""
    rows, cols, tz, blocks = [], [], [], []
    ix = np.ix_(_ROWS, _COLS)
    for e in range(len(asm.element_left)):
        off = int(asm.element_left[e])
        for b, z in ((asm.element_b_left[e], off + 5), (asm.element_b_right[e], off + 11)):
            if np.any(b):
                rows.append([off + r for r in _ROWS])
                cols.append([off + c for c in _COLS])
                tz.append(z)
                blocks.append(b[ix])
    for node, ip in enumerate(asm.node_polar_inertia):
        if ip != 0.0:
            rows.append([6 * node + 3] * 4)
            cols.append([6 * node + 4] * 4)
            tz.append(6 * node + 5)
            blk = np.zeros((4, 4))
            blk[0, 0] = ip
            blocks.append(blk)
    nb_ = len(rows)
    return (np.array(rows, dtype=np.int64).reshape(nb_, 4), np.array(cols, dtype=np.int64).reshape(nb_, 4),
            np.array(tz, dtype=np.int64).reshape(nb_), np.array(blocks, dtype=float).reshape(nb_, 4, 4))


def torsion_springs(rotor: Rotor, stiffness_rows: np.ndarray, damping_rows: np.ndarray, kl: int) -> np.ndarray:
    """(ne, 4): left node, right node, torsional stiffness k_t [N·m/rad] and damping c_t [N·m·s/rad] of
    every shaft element and coupling, whose strain the kernels take as the Cardan-consistent twist.

    Read off the assembled row-band K and C: the θz_left–θz_right entry is −k_t (−c_t) of the element
    alone (bearings, disks and the motor only fill their node's own block)."""
    rows = []
    for e in rotor.elements:
        i, j = 6 * e.left + 5, 6 * e.right + 5
        rows.append([e.left, e.right, -stiffness_rows[i, kl + j - i], -damping_rows[i, kl + j - i]])
    return np.array(rows, dtype=float).reshape(len(rows), 4)


def csr_pattern(bands) -> tuple:
    """One CSR pattern of the non-zeros of row band matrices: (ptr, idx, values (len(bands), nnz)).

    ptr and idx are unsigned: numba then indexes with them without the negative-index fix-up it
    adds for signed values it cannot prove non-negative (3× on these short loops)."""
    n, width = bands[0].shape
    kl = (width - 1) // 2
    nonzero = np.zeros((n, width), dtype=bool)
    for ab in bands:
        nonzero |= ab != 0.0
    rows, offs = np.nonzero(nonzero)            # row-major: sorted by row, then column
    cols = rows + offs - kl
    ptr = np.zeros(n + 1, dtype=np.uint64)
    ptr[1:] = np.cumsum(np.bincount(rows, minlength=n))
    values = np.array([ab[rows, offs] for ab in bands], dtype=float).reshape(len(bands), rows.size)
    return ptr, cols.astype(np.uint64), values


def _drive(rotor: Rotor, source):
    """The drive vector and table of the kernels, and the top speed of the source [rad/s]."""
    m = rotor.motor_node
    ld = rotor.load.node if (rotor.load is not None and rotor.load.node is not None) else m
    visc = rotor.load.viscous if rotor.load is not None else 0.0
    quad = rotor.load.quadratic if rotor.load is not None else 0.0
    empty = np.zeros(1)
    tab = (empty, empty, empty)
    if isinstance(source, Motor):
        if source.node != m:
            raise ValueError(f"the motor acts on node {source.node} but the rotor's motor node is {m}")
        if source.characteristic == "linear":
            code, p0, p1, top = 0, source.stall_torque, source.no_load_speed, source.no_load_speed
        elif source.characteristic == "ramp":
            code, p0, p1, top = 1, source.initial_torque, source.torque_rate, None
        else:
            code, p0, p1 = 2, 0.0, 0.0
            tab = (np.asarray(source.table_speed), np.asarray(source.table_torque), empty)
            top = max(source.table_speed)
    elif isinstance(source, PrescribedSpeed):
        code, p0, p1 = 3, 0.0, 0.0
        tab = source.arrays()
        top = source.max_speed
    elif isinstance(source, FreeSpin):
        code, p0, p1, top = 4, 0.0, 0.0, None
    else:
        raise TypeError(f"source must be a rotorlib Motor, PrescribedSpeed or FreeSpin, got {type(source).__name__}")
    drive = np.array([code, m, p0, p1, ld, visc, quad, rotor.gravity, 0.0], dtype=float)
    return drive, tuple(np.ascontiguousarray(a, dtype=float) for a in tab), top


def row_band(ab: np.ndarray, kl: int) -> np.ndarray:
    """LAPACK band storage ab[kl + i − j, j] to the kernels' row storage rows[i, kl + j − i]."""
    n = ab.shape[1]
    rows = np.zeros((n, 2 * kl + 1))
    for d in range(-kl, kl + 1):
        i = np.arange(max(0, -d), min(n, n - d))
        rows[i, kl + d] = ab[kl - d, i + d]
    return rows


def build_model(rotor: Rotor, source):
    """The tuple of arrays the kernels read, and the top speed of the source [rad/s]."""
    asm = assemble(rotor)
    g_rows, g_cols, g_tz, g_b = gyroscopic_blocks(rotor, asm)
    unb = np.array([[u.node, u.mass, u.eccentricity, u.phase] for u in rotor.unbalances], dtype=float)
    unb = unb.reshape(len(rotor.unbalances), 4)
    drive, tab, top = _drive(rotor, source)
    kl = int(asm.bandwidth)
    mass, stiffness, damping = (row_band(ab, kl) for ab in (asm.mass_band, asm.stiffness_band, asm.damping_band))
    model = (mass, stiffness, damping, kl, g_rows, g_cols, g_tz, g_b,
             np.ascontiguousarray(asm.gravity_force), unb, drive) + tab \
        + (torsion_springs(rotor, stiffness, damping, kl),)
    model += csr_pattern(model[:3])
    return model, asm, top


def static_deflection(rotor: Rotor, asm) -> np.ndarray:
    """Deflection under the weight [m, rad]: K x = W on the DOFs held by the bearings (not θz)."""
    x = np.zeros(rotor.n_dof)
    if rotor.gravity == 0.0:
        return x
    keep = np.array([i for i in range(rotor.n_dof) if i % 6 != 5])
    Ks = asm.K[keep][:, keep].tocsc()
    diag = np.abs(Ks.diagonal())
    held = keep[diag > 0]
    Ks = asm.K[held][:, held].tocsc()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            sol = spla.spsolve(Ks, asm.gravity_force[held])
    except Exception:
        sol = None
    if sol is None or not np.all(np.isfinite(sol)) or np.linalg.norm(Ks @ sol - asm.gravity_force[held]) > \
            1e-6 * max(np.linalg.norm(asm.gravity_force[held]), 1e-30):
        warnings.warn("the rotor is not held against its weight (singular stiffness): starting from x = 0",
                      stacklevel=3)
        return x
    x[held] = sol
    return x


def _check_mass(rotor: Rotor, asm) -> None:
    """Every DOF must carry inertia: a massless one makes the equations of motion singular."""
    diag = asm.mass_band[asm.bandwidth]
    zero = np.nonzero(diag <= 0.0)[0]
    if zero.size:
        node, k = divmod(int(zero[0]), 6)
        raise ValueError(f"rotor {rotor.name!r}: node {node} has no inertia in {DOFS[k]} (it is, e.g., the end of a "
                         f"massless coupling); give the coupling a mass/inertia, put a disk or a shaft segment on "
                         f"that node, or a motor inertia for theta_z")


def _check_inputs(rotor, t_end, save_dt, initial_speed_rpm):
    if not isinstance(rotor, Rotor):
        raise TypeError(f"run_up() takes a rotorlib.Rotor, got {type(rotor).__name__}")
    for name, value, hi in (("t_end", t_end, 1e4), ("save_dt", save_dt, 1.0)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) or \
                not math.isfinite(value) or not 0 < value <= hi:
            raise ValueError(f"run_up {name} = {value!r} [s] is not allowed; expected a number in (0, {hi}]")
    if save_dt > t_end:
        raise ValueError(f"run_up save_dt = {save_dt} s is longer than t_end = {t_end} s")
    if isinstance(initial_speed_rpm, bool) or not isinstance(initial_speed_rpm, (int, float)) or \
            not math.isfinite(initial_speed_rpm) or not 0 <= initial_speed_rpm <= 1e5:
        raise ValueError(f"run_up initial_speed_rpm = {initial_speed_rpm!r} is not allowed; "
                         f"expected a number in [0, 100000] rpm")
    if t_end / save_dt > 2e7:
        raise ValueError(f"run_up would save {t_end / save_dt:.3g} samples (t_end / save_dt); at most 2e7")


def _step_size(method: Method, top_speed, save_dt):
    """The fixed step [s] of a method, shortened so that save_dt is a whole number of steps."""
    if isinstance(method, HHT):
        if method.dt is not None:
            dt = method.dt
        else:
            f_max = method.max_frequency_hz
            if f_max is None:
                if top_speed is None:
                    raise ValueError("HHT needs dt or max_frequency_hz for a source without a top speed "
                                     "(torque ramp or free spin)")
                f_max = max(4.0 * top_speed / (2.0 * math.pi), 50.0)
            dt = 1.0 / (method.points_per_period * f_max)
    elif isinstance(method, RK4):
        dt = method.dt
    else:
        dt = method.fixed_dt if method.fixed_dt is not None else method.first_step
    if dt >= save_dt:
        return save_dt, 1
    every = int(math.ceil(save_dt / dt - 1e-9))
    return save_dt / every, every


def run_up(rotor: Rotor, t_end: float, *, method: Method = HHT(), source: Source = None,
           save_dt: float = 1e-4, initial_speed_rpm: float = 0.0, static_start: bool = True,
           progress: Optional[bool] = None, chunk_s: float = 0.5, checkpoint="auto",
           checkpoint_every_s: float = 60.0, resume=None) -> xr.Dataset:
    """Run-up from rest with the rotation angle as an unknown; the full non-linear model.

    `source` defaults to the rotor's `[motor]`; `PrescribedSpeed` is the ideal source. Returns the
    run-up dataset of the interface (time [s], displacements [m, rad], speed, torque, energies [J]).
    A diverging run raises SolverError with the part computed so far in `.partial`; Ctrl-C returns
    the part computed so far with attrs status = "interrupted".

    `checkpoint` (a path) writes the whole state every `checkpoint_every_s` seconds of wall time and
    when the run stops early; the default "auto" does so into resultsdir("checkpoints") under a
    name made of the run's hash, and removes the file when the run completes; None turns it off.
    `resume` (a checkpoint path, or True for the auto checkpoint of this very run) continues from
    it, and the result equals the uninterrupted run's bit for bit.
    """
    _check_inputs(rotor, t_end, save_dt, initial_speed_rpm)
    if not isinstance(method, (HHT, RK45, RK4)):
        raise TypeError(f"method must be rl.HHT(...), rl.RK45(...) or rl.RK4(...), got {method!r}")
    if source is None:
        if rotor.motor is None:
            raise ValueError(f"rotor {rotor.name!r} has no [motor]: give source=rl.PrescribedSpeed(...) "
                             f"or add a [motor] table to the rotor file")
        source = rotor.motor
    if isinstance(source, PrescribedSpeed) and initial_speed_rpm != 0.0:
        raise ValueError("initial_speed_rpm does not apply to a PrescribedSpeed source: its profile sets it")
    if not (isinstance(checkpoint_every_s, (int, float)) and checkpoint_every_s > 0):
        raise ValueError(f"checkpoint_every_s = {checkpoint_every_s!r}; expected a positive number of seconds")
    model, asm, top = build_model(rotor, source)
    _check_mass(rotor, asm)
    warn_aliasing(save_dt, top)
    n = rotor.n_dof
    m = rotor.motor_node
    im = 6 * m + 5
    dt, save_every = _step_size(method, top, save_dt)
    save_dt = dt * save_every
    nsave = int(math.floor(t_end / save_dt + 1e-9)) + 1

    x = static_deflection(rotor, asm) if static_start else np.zeros(n)
    v = np.zeros(n)
    if isinstance(source, PrescribedSpeed):
        angle0, speed0, _ = K.prescribed_motion(0.0, *model[11:14])
        x[im], v[im] = angle0, speed0
    else:
        v[im] = initial_speed_rpm * RPM
    a = np.zeros(n)
    en = np.empty(5)
    fprev = np.zeros(n)
    status, torque0 = K.start_state(model, x, v, method.alpha if isinstance(method, HHT) else 0.0, a, en, fprev)
    if status != K.OK:
        raise SolverError(f"run_up could not start: {_STATUS_TEXT[status]} at t = 0", time=0.0, step=dt,
                          reason=_STATUS_TEXT[status])

    out_x = np.full((nsave, n), np.nan)
    out_v = np.full((nsave, n), np.nan)
    out_torque = np.full(nsave, np.nan)
    out_energy = np.full((nsave, 6), np.nan)
    out_time = np.full(nsave, np.nan)
    out_time[0], out_x[0], out_v[0], out_torque[0] = 0.0, x, v, torque0
    out_energy[0] = [en[0], en[1], en[2], 0.0, 0.0, en[4]]
    save_index = 1

    show = progress if progress is not None else None
    bar = None
    wall0 = _time.perf_counter()
    t = 0.0
    status, reason, iterations, steps = K.OK, "", 0, 0
    counters = np.zeros(3, dtype=np.int64)
    if isinstance(method, HHT):
        acc_work = np.zeros(2)
        torque_prev = np.array([torque0])   # fprev: the α-part of the initial forces, from start_state
    else:
        y = np.concatenate([x, v, [0.0, 0.0]])
        h = dt
        next_save = save_dt
        if isinstance(method, RK45):
            ctab, atab, b5, b4 = K._C, K._A, K._B5, K._B4
            adaptive = method.fixed_dt is None
            rtol, atol, hmin = method.rtol, method.atol, method.min_step
        else:
            ctab, atab, b5, b4 = K._C4, K._A4, K._B4C, K._B4C
            adaptive, rtol, atol, hmin = False, 1.0, 1.0, dt
    ident = _identity(rotor, method, source, t_end, save_dt, initial_speed_rpm, static_start)
    hht = isinstance(method, HHT)
    auto_path = None
    if checkpoint == "auto" or resume is True:
        from ..project import resultsdir

        auto_path = resultsdir("checkpoints", f"run_up_{ident[:20]}.npz")
    auto = checkpoint == "auto"
    if auto:
        checkpoint = auto_path
    if resume is True:
        resume = auto_path

    def state():
        common = dict(identity=ident, t=t, steps=steps, save_index=save_index, iterations=iterations,
                      out_x=out_x[:save_index], out_v=out_v[:save_index], out_torque=out_torque[:save_index],
                      out_energy=out_energy[:save_index], out_time=out_time[:save_index], counters=counters)
        if hht:
            return dict(common, x=x, v=v, a=a, acc_work=acc_work, fprev=fprev, torque_prev=torque_prev)
        return dict(common, y=y, h=h, next_save=next_save)

    if resume is not None:
        saved = _read_checkpoint(resume, ident)
        t, steps, save_index = float(saved["t"]), int(saved["steps"]), int(saved["save_index"])
        iterations = int(saved["iterations"])
        for name, arr in (("out_x", out_x), ("out_v", out_v), ("out_torque", out_torque),
                          ("out_energy", out_energy), ("out_time", out_time)):
            arr[:save_index] = saved[name]
        counters[:] = saved["counters"]
        if hht:
            x[:], v[:], a[:] = saved["x"], saved["v"], saved["a"]
            acc_work[:], fprev[:], torque_prev[:] = saved["acc_work"], saved["fprev"], saved["torque_prev"]
        else:
            y[:], h, next_save = saved["y"], float(saved["h"]), float(saved["next_save"])
    last_checkpoint = _time.perf_counter()
    try:
        while t < t_end - 0.5 * save_dt and status == K.OK:
            # chunks of simulated time: no Python per step, a progress update per chunk
            t_stop = min(t_end, t + max(chunk_s, save_dt))
            t_stop = round(t_stop / save_dt) * save_dt
            if isinstance(method, HHT):
                status, t, steps, save_index, it = K.hht_run(
                    model, x, v, a, t, t_stop, dt, method.alpha, method.newton_tol, method.newton_rtol,
                    method.max_iterations,
                    method.jacobian_every_iteration, method.refactor_every, save_every, steps, save_index, out_x, out_v, out_torque,
                    out_energy, out_time, acc_work, fprev, torque_prev, method.rate_safety)
                iterations += it
            else:
                status, t, h, next_save, save_index = K.rk_run(
                    model, y, t, t_stop, h, rtol, atol, adaptive, isinstance(method, RK4), hmin, save_dt,
                    next_save, save_index, out_x, out_v, out_torque, out_energy, out_time, counters,
                    ctab, atab, b5, b4)
            now = _time.perf_counter()
            elapsed = now - wall0
            if checkpoint is not None and status == K.OK and now - last_checkpoint >= checkpoint_every_s:
                _write_checkpoint(checkpoint, state())
                last_checkpoint = now
            if bar is None and (show or (show is None and elapsed > 2.0 and t < 0.5 * t_end)):
                from tqdm import tqdm
                bar = tqdm(total=float(t_end), unit="s", desc=f"run_up {rotor.name}", leave=False,
                           mininterval=5.0, bar_format="{desc}: {n:.2f}/{total:.2f} s simulated "
                                                       "[{elapsed}<{remaining}]{postfix}")
            if bar is not None:
                bar.set_postfix_str(f"{out_v[save_index - 1, im] / RPM:.0f} rpm", refresh=False)
                bar.update(round(min(float(t), float(t_end)), 6) - bar.n)
    except KeyboardInterrupt:
        status, reason = -1, "interrupted by the user (KeyboardInterrupt)"
    finally:
        if bar is not None:
            bar.close()
    wall = _time.perf_counter() - wall0
    if status not in (K.OK, -1):
        reason = _STATUS_TEXT[status]
    if checkpoint is not None and status != K.OK:
        _write_checkpoint(checkpoint, state())
    elif auto and status == K.OK and checkpoint.exists():
        checkpoint.unlink()
    ds = _dataset(rotor, method, source, out_time[:save_index], out_x[:save_index], out_v[:save_index],
                  out_torque[:save_index], out_energy[:save_index], dt, save_dt, t_end,
                  initial_speed_rpm, static_start)
    ds.attrs.update(status={K.OK: "completed", -1: "interrupted"}.get(status, "failed"), reason=reason,
                    wall_time_s=float(wall), steps=int(steps if isinstance(method, HHT) else counters[0]),
                    newton_iterations=int(iterations), rejected_steps=int(counters[1]),
                    rhs_evaluations=int(counters[2]))
    if status not in (K.OK, -1):
        speed = ds.speed_rpm.values[-1] if ds.sizes["time"] else float("nan")
        raise SolverError(f"run_up of {rotor.name!r} failed at t = {t:.6g} s (step {dt:.3g} s, speed "
                          f"{speed:.0f} rpm): {reason}; the part computed so far is in .partial",
                          time=t, step=dt, reason=reason, partial=ds)
    return ds


def _identity(rotor, method, source, t_end, save_dt, initial_speed_rpm, static_start) -> str:
    """A hash of everything that determines a run, to refuse resuming a different one."""
    text = repr((rotor, method, source, float(t_end), float(save_dt), float(initial_speed_rpm), bool(static_start)))
    return hashlib.sha256(text.encode()).hexdigest()


def _write_checkpoint(path, state: dict) -> None:
    """Write the run state atomically (temporary file, then rename) [npz]."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **{k: np.asarray(v) for k, v in state.items()})
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _read_checkpoint(path, identity: str) -> dict:
    """Load a checkpoint and check that it belongs to this run."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"run_up resume: no checkpoint at {path}")
    with np.load(path, allow_pickle=False) as data:
        saved = {k: data[k] for k in data.files}
    if str(saved.get("identity")) != identity:
        raise ValueError(f"run_up resume: checkpoint {path} belongs to a different run (rotor, method, source "
                         f"or times differ); start without resume= or give the matching checkpoint")
    return saved


def _variable(dims, data, attrs=None) -> xr.Variable:
    """An xarray Variable of a NumPy array, built without xarray's duck-array probing: for every array
    it checks whether it is a dask array, which imports dask.array (installed for the studies): 0.45–0.5 s
    of a fresh process's first run_up, for a result that holds NumPy arrays only."""
    return xr.Variable(dims, np.asarray(data), attrs, fastpath=True)


def _dataset(rotor, method, source, time, xq, vq, torque, energy, dt, save_dt, t_end, initial_speed_rpm,
             static_start) -> xr.Dataset:
    nn = rotor.n_nodes
    m = rotor.motor_node
    im = 6 * m + 5
    ns = time.shape[0]
    disp = xq.reshape(ns, nn, 6).copy()
    disp[:, m, 5] = 0.0                      # θz: twist relative to the motor node
    angle = xq[:, im]
    speed = vq[:, im]
    angvel = vq.reshape(ns, nn, 6)[:, :, 5].copy()
    angvel[:, [k for k in range(nn) if k != m]] += speed[:, None]
    angvel[:, m] = speed
    elems = rotor.elements
    left = np.array([e.left for e in elems], dtype=int)
    right = np.array([e.right for e in elems], dtype=int)
    psi = disp[:, :, 5]
    torsion = psi[:, right] - psi[:, left]
    tx, ty = disp[:, :, 3], disp[:, :, 4]
    # physics.md §3: the Cardan angle θz of a tilting node carries −(a²/4) sin 2Ωt of a steady conical
    # whirl although nothing twists; the corrected twist removes it.
    corrected = torsion + 0.5 * (tx[:, right] - tx[:, left]) * (ty[:, left] + ty[:, right])
    e0 = energy[0, :3].sum() if ns else 0.0
    residual = energy[:, 0] + energy[:, 1] + energy[:, 2] + energy[:, 3] - e0 - energy[:, 4]
    var = _variable
    ds = xr.Dataset(
        data_vars=dict(
            displacement=var(("time", "node", "dof"), disp,
                             {"units": "m or rad", "description": "u, v, w [m], θx, θy [rad], θz: twist relative "
                                                                  "to the motor node [rad]"}),
            angle=var(("time",), angle, {"units": "rad", "description": "whole rotation of the motor node"}),
            speed_rpm=var(("time",), speed / RPM, {"units": "rpm", "description": "speed of the motor node"}),
            angular_velocity=var(("time", "node"), angvel, {"units": "rad/s"}),
            motor_torque=var(("time",), torque, {"units": "N m", "description": "torque of the source"}),
            torsion=var(("time", "element"), torsion,
                        {"units": "rad", "definition": "plain: theta_z(right node) - theta_z(left node)"}),
            torsion_corrected=var(("time", "element"), corrected,
                                  {"units": "rad", "definition": "theta_z2 - theta_z1 + 0.5 (theta_x2 - theta_x1) "
                                                                 "(theta_y1 + theta_y2) (physics.md section 3)"}),
            kinetic_energy=var(("time",), energy[:, 0], {"units": "J"}),
            strain_energy=var(("time",), energy[:, 1], {"units": "J", "description": "shaft, couplings, bearings"}),
            potential_energy=var(("time",), energy[:, 2], {"units": "J", "description": "weight"}),
            dissipated_energy=var(("time",), energy[:, 3], {"units": "J"}),
            input_work=var(("time",), energy[:, 4], {"units": "J", "description": "work of the source and load torques"}),
            angular_momentum=var(("time",), energy[:, 5],
                                 {"units": "kg m2/s", "description": "momentum conjugate to the rotation: "
                                                                    "sum of dT/d(theta_z dot) over the nodes"}),
            energy_residual=var(("time",), residual,
                                {"units": "J", "description": "T + U + V + D - (T0 + U0 + V0) - W: numerical"}),
        ),
        coords=dict(time=var("time", time, {"units": "s"}), node=var("node", np.arange(nn)), dof=var("dof", list(DOFS)),
                    element=var("element", np.arange(len(elems))),
                    element_kind=var("element", [e.kind for e in elems]),
                    node_z=var("node", rotor.node_z, {"units": "m"})),
    )
    if isinstance(source, Motor):
        src = {"kind": "motor", **{k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(source).items()}}
    elif isinstance(source, PrescribedSpeed):
        src = {"kind": "prescribed_speed", "time": list(source.time), "speed_rpm": list(source.speed_rpm)}
    else:
        src = {"kind": "free_spin"}
    params = {"rotor": rotor.name, "t_end": float(t_end), "save_dt": float(save_dt),
              "initial_speed_rpm": float(initial_speed_rpm), "static_start": bool(static_start), "source": src}
    ds.attrs.update(
        title=f"run-up of {rotor.name}",
        parameters=json.dumps(params, sort_keys=True),
        method=repr(method),
        method_settings=json.dumps({"name": type(method).__name__, **asdict(method), "dt": dt}, sort_keys=True),
        source=src["kind"],
        motor_node=int(m),
        dt=float(dt),
        torsion_definition="torsion: plain theta_z difference; torsion_corrected: with the Cardan correction",
    )
    if rotor.source_file:
        ds.attrs["rotor_file"] = str(rotor.source_file)
    if rotor.source_sha256:
        ds.attrs["rotor_file_sha256"] = rotor.source_sha256
    return ds
