"""Campbell diagram, mode tracking, mode shapes, critical speeds and the critical speed map.

All results are xarray Datasets (netCDF-safe attributes). The eigenproblems are those of
`rotorlib.modal._linear` (state-space, block-split when the matrices decouple).

Mode tracking: the modes at one speed are matched to those at the previous speed by the
mass-weighted MAC of their (complex) displacement eigenvectors plus the distance of the
frequencies to a linear extrapolation of each curve, as a linear assignment
(`scipy.optimize.linear_sum_assignment`). More modes than asked are tracked (``margin``), the
first ``n_modes`` in order of frequency at the first speed are returned: ``mode=k`` is one
continuous curve, also where curves cross.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace as _replace

import numpy as np
import scipy.optimize as opt
import xarray as xr

from ..model import DOFS, RPM, Rotor
from ._linear import LinearModel, Modes

__all__ = ["campbell", "critical_speeds", "critical_speed_map", "mode_shapes", "track"]

TRACK_MARGIN = 6          # modes tracked beyond n_modes
FREQ_WEIGHT = 1.0         # weight of the relative frequency distance against 1 − MAC
UNMATCHED_COST = 1.5      # cost above which a tracked mode is left without continuation (NaN)


# ---------------------------------------------------------------------------------------------
# input checks
def _check_rotor(rotor):
    if not isinstance(rotor, Rotor):
        raise TypeError(f"expected a rotorlib.Rotor (e.g. from rl.load_rotor), got {type(rotor).__name__}")


def _check_n_modes(n_modes, rotor, name="n_modes", clamp=False):
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)):
        raise ValueError(f"{name} must be a positive integer, got {n_modes!r}")
    if n_modes < 1:
        raise ValueError(f"{name} must be at least 1, got {n_modes}")
    if clamp:
        return int(n_modes)
    if n_modes > rotor.n_dof:
        raise ValueError(f"{name}={n_modes} is more than the model's {rotor.n_dof} degrees of freedom")
    return int(n_modes)


def _check_speeds(speeds_rpm):
    try:
        s = np.asarray(speeds_rpm, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"speeds_rpm must be a sequence of numbers, got {speeds_rpm!r}") from None
    if s.size == 0:
        raise ValueError("speeds_rpm is empty: give at least one speed [rpm]")
    if not np.all(np.isfinite(s)):
        raise ValueError("speeds_rpm contains non-finite values")
    if s.size > 1 and np.any(np.diff(s) <= 0):
        k = int(np.flatnonzero(np.diff(s) <= 0)[0])
        raise ValueError(f"speeds_rpm must be strictly increasing; speeds_rpm[{k}] = {s[k]} is followed by "
                         f"{s[k + 1]}")
    return s


def _not_enough(found, n_modes, speed):
    raise ValueError(f"n_modes={n_modes} is more than the {found} oscillatory (non rigid-body) modes the model "
                     f"has at {speed:g} rpm")


# ---------------------------------------------------------------------------------------------
# tracking
class Tracked:
    """Tracked modes over speeds: arrays (n_speeds, n_track) and the last eigenvectors."""

    def __init__(self, speeds_rpm, eigenvalue, whirl, kind, ratio, vectors_last, block, vectors=None):
        self.speeds_rpm = speeds_rpm
        self.eigenvalue = eigenvalue
        self.whirl = whirl
        self.kind = kind
        self.ratio = ratio
        self.vectors_last = vectors_last
        self.block = block
        self.vectors = vectors  # (n_speeds, n_dof, n_track) when kept

    @property
    def frequency_hz(self):
        return self.eigenvalue.imag / (2 * math.pi)


def _assign(model: LinearModel, prev_vec, f_pred, cand: Modes, prev_block, f_scale):
    """Indices into `cand` continuing each tracked mode (−1 where none fits).

    Cost of a pair: (1 − MAC) + |f − f_pred| / max(|f_pred|, f_scale), with f_scale the
    frequency step of the 1X line over the speed step. A tracked mode whose best pair costs
    more than UNMATCHED_COST (it left the candidate set, e.g. a backward branch falling to 0 Hz
    into the rigid-body range) is left unmatched instead of taking another mode's continuation.
    """
    n_t = prev_vec.shape[1]
    if len(cand) == 0:
        return np.full(n_t, -1)
    mac = model.block_mac(prev_vec, prev_block, cand.vectors, cand.block)
    fc = cand.frequency_hz
    scale = np.maximum(np.abs(f_pred), f_scale)[:, None]
    cost = (1.0 - mac) + FREQ_WEIGHT * np.abs(fc[None, :] - f_pred[:, None]) / scale
    # A mode never changes block (decoupled lateral / axial / torsional parts).
    cost = np.where(prev_block[:, None] == cand.block[None, :], cost, np.inf)
    cost = np.where(np.isfinite(f_pred)[:, None], cost, np.inf)
    # Dummy columns: "no continuation" at a fixed cost.
    full = np.concatenate([np.minimum(cost, 1e9), np.full((n_t, n_t), UNMATCHED_COST)], axis=1)
    rows, cols = opt.linear_sum_assignment(full)
    out = np.full(n_t, -1)
    real = cols < len(cand)
    out[rows[real]] = cols[real]
    return out


def track(model: LinearModel, speeds_rpm, n_track, *, keep_vectors=False) -> Tracked:
    """Solve at every speed and follow `n_track` modes (the lowest at the first speed)."""
    ns = len(speeds_rpm)
    lam = np.full((ns, n_track), np.nan + 1j * np.nan)
    whirl = np.full((ns, n_track), "none", dtype=object)
    kind = np.full((ns, n_track), "mixed", dtype=object)
    ratio = np.full((ns, n_track), np.nan)
    vectors = np.zeros((ns, model.n_dof, n_track), complex) if keep_vectors else None
    n_want = n_track + TRACK_MARGIN
    first = model.solve(speeds_rpm[0] * RPM, n_want)
    n_track = min(n_track, len(first))
    lam, whirl, kind, ratio = lam[:, :n_track], whirl[:, :n_track], kind[:, :n_track], ratio[:, :n_track]
    if keep_vectors:
        vectors = vectors[:, :, :n_track]
    cur = first.take(np.arange(n_track))
    block = cur.block.copy()
    prev_vec = cur.vectors.copy()
    last_f = np.full(n_track, np.nan)
    prev_f = np.full(n_track, np.nan)
    last_s = np.full(n_track, np.nan)
    prev_s = np.full(n_track, np.nan)
    for i, s in enumerate(speeds_rpm):
        if i > 0:
            cand = model.solve(s * RPM, n_want)
            # Linear extrapolation of each curve from its last two values (the last one alone
            # after a gap).
            with np.errstate(invalid="ignore", divide="ignore"):
                slope = (last_f - prev_f) / (last_s - prev_s)
            f_pred = np.where(np.isfinite(slope), last_f + slope * (s - last_s), last_f) / (2 * math.pi)
            f_scale = max(abs(s - speeds_rpm[i - 1]) / 60.0, 1e-9)
            idx = _assign(model, prev_vec, f_pred, cand, block, f_scale)
            cur_lam = np.full(n_track, np.nan + 1j * np.nan)
            cur_vec = prev_vec.copy()
            ok = idx >= 0
            cur_lam[ok] = cand.eigenvalue[idx[ok]]
            cur_vec[:, ok] = cand.vectors[:, idx[ok]]
            cur = Modes(cur_lam, cur_vec, block)
        w, k, r = model.classify(cur)
        good = np.isfinite(cur.eigenvalue)
        prev_f = np.where(good, last_f, prev_f)
        prev_s = np.where(good, last_s, prev_s)
        last_f = np.where(good, cur.eigenvalue.imag, last_f)
        last_s = np.where(good, s, last_s)
        lam[i] = cur.eigenvalue
        whirl[i, good], kind[i, good], ratio[i, good] = w[good], k[good], r[good]
        if keep_vectors:
            vectors[i] = cur.vectors
        prev_vec = cur.vectors
    return Tracked(np.asarray(speeds_rpm, float), lam, whirl, kind, ratio, prev_vec, block, vectors)


def _attrs(rotor_: Rotor, model: LinearModel, **parameters):
    rotor = rotor_
    attrs = {
        "method": model.method + "; modes tracked by mass-weighted MAC + frequency proximity "
                                 "(scipy.optimize.linear_sum_assignment); rigid-body modes left out",
        "parameters": json.dumps(parameters, default=float),
        "rotor_name": rotor.name,
        "damped": int(model.damped),
    }
    if rotor.source_file:
        attrs["rotor_file"] = str(rotor.source_file)
    if rotor.source_sha256:
        attrs["rotor_file_sha256"] = str(rotor.source_sha256)
    return attrs


# ---------------------------------------------------------------------------------------------
# Campbell
def campbell(rotor: Rotor, speeds_rpm, n_modes: int = 8, *, damped: bool = True) -> xr.Dataset:
    """Campbell diagram: damped natural frequencies of the tracked modes against spin speed.

    Returns a Dataset with dims (speed_rpm, mode): frequency_hz (Im λ / 2π), damping_ratio
    (−Re λ / |λ|), whirl ("forward", "backward", "none"), kind ("lateral", "axial",
    "torsional", "mixed": > 90 % of the mean of kinetic and strain energy in that DOF group),
    whirl_ratio ((|fwd|² − |bwd|²)/(|fwd|² + |bwd|²)), eigenvalue_real, eigenvalue_imag [1/s].
    `mode=k` is one tracked curve; modes are numbered by frequency at the first speed.
    """
    _check_rotor(rotor)
    n_modes = _check_n_modes(n_modes, rotor)
    speeds = _check_speeds(speeds_rpm)
    model = LinearModel(rotor, damped=damped)
    return _campbell(model, speeds, n_modes)


def _campbell(model: LinearModel, speeds, n_modes, tracked=None) -> xr.Dataset:
    rotor = model.rotor
    tr = tracked if tracked is not None else track(model, speeds, n_modes + TRACK_MARGIN)
    if tr.eigenvalue.shape[1] < n_modes:
        _not_enough(tr.eigenvalue.shape[1], n_modes, speeds[0])
    sl = slice(0, n_modes)
    lam = tr.eigenvalue[:, sl]
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = -lam.real / np.abs(lam)
    dims = ("speed_rpm", "mode")
    ds = xr.Dataset(
        {
            "frequency_hz": (dims, lam.imag / (2 * math.pi), {"long_name": "damped natural frequency",
                                                              "units": "Hz"}),
            "damping_ratio": (dims, zeta, {"long_name": "damping ratio -Re(lambda)/|lambda|", "units": "1"}),
            "whirl": (dims, tr.whirl[:, sl].astype(str), {"long_name": "whirl direction"}),
            "kind": (dims, tr.kind[:, sl].astype(str), {"long_name": "mode kind by energy fraction"}),
            "whirl_ratio": (dims, tr.ratio[:, sl], {"long_name": "(|forward|^2-|backward|^2)/(sum)", "units": "1"}),
            "eigenvalue_real": (dims, lam.real, {"units": "1/s"}),
            "eigenvalue_imag": (dims, lam.imag, {"units": "rad/s"}),
        },
        coords={"speed_rpm": ("speed_rpm", speeds, {"units": "rpm", "long_name": "spin speed"}),
                "mode": ("mode", np.arange(n_modes), {"long_name": "tracked mode index"})},
    )
    ds.attrs.update(_attrs(rotor, model, speeds_rpm=[float(s) for s in speeds], n_modes=n_modes,
                           n_tracked=int(tr.eigenvalue.shape[1]), rotor=rotor.name))
    ds.attrs["n_modes"] = int(n_modes)
    ds.attrs["title"] = f"Campbell diagram of {rotor.name}"
    return ds


# ---------------------------------------------------------------------------------------------
# mode shapes
def _shape_normalise(model, X, kind):
    """Scale every column so its largest primary component is 1 (real, positive)."""
    out = np.empty_like(X)
    local = np.arange(model.n_dof) % 6
    primary = {"lateral": np.isin(local, (0, 1)), "axial": local == 2, "torsional": local == 5}
    for j in range(X.shape[1]):
        x = X[:, j]
        mask = primary.get(kind[j], np.ones(model.n_dof, bool))
        if not np.any(np.abs(x[mask]) > 1e-9 * np.abs(x).max()):
            mask = np.ones(model.n_dof, bool)
        k = np.flatnonzero(mask)[np.argmax(np.abs(x[mask]))]
        out[:, j] = x / x[k] if x[k] != 0 else x
    return out


def mode_shapes(rotor: Rotor, speed_rpm: float, modes=None, n_modes: int = 8, *, damped: bool = True,
                step_rpm: float = 500.0) -> xr.Dataset:
    """Complex mode shapes at one speed, numbered as in `campbell` (tracked from 0 rpm).

    Dataset dims (mode, node, dof): shape_real, shape_imag (normalised: the largest translation
    of the mode's kind is 1 + 0j), and per mode frequency_hz, damping_ratio, whirl, kind;
    coordinate z (node) [m]. `modes` selects mode indices (default: all n_modes).
    """
    _check_rotor(rotor)
    n_modes = _check_n_modes(n_modes, rotor)
    speed = float(speed_rpm)
    if not math.isfinite(speed) or speed < 0:
        raise ValueError(f"speed_rpm must be a finite number >= 0, got {speed_rpm!r}")
    model = LinearModel(rotor, damped=damped)
    steps = max(1, int(math.ceil(speed / step_rpm)))
    speeds = np.linspace(0.0, speed, steps + 1) if speed > 0 else np.array([0.0])
    tr = track(model, speeds, n_modes + TRACK_MARGIN)
    if tr.eigenvalue.shape[1] < n_modes:
        _not_enough(tr.eigenvalue.shape[1], n_modes, 0.0)
    sel = np.arange(n_modes) if modes is None else np.atleast_1d(np.asarray(modes, dtype=int))
    if np.any(sel < 0) or np.any(sel >= n_modes):
        raise ValueError(f"modes must be indices in [0, {n_modes - 1}], got {modes!r}")
    lam = tr.eigenvalue[-1, sel]
    kind = tr.kind[-1, sel]
    X = _shape_normalise(model, tr.vectors_last[:, sel], kind)
    X = X.reshape(rotor.n_nodes, len(DOFS), len(sel)).transpose(2, 0, 1)
    ds = xr.Dataset(
        {
            "shape_real": (("mode", "node", "dof"), X.real),
            "shape_imag": (("mode", "node", "dof"), X.imag),
            "frequency_hz": ("mode", lam.imag / (2 * math.pi), {"units": "Hz"}),
            "damping_ratio": ("mode", -lam.real / np.abs(lam), {"units": "1"}),
            "whirl": ("mode", tr.whirl[-1, sel].astype(str)),
            "kind": ("mode", kind.astype(str)),
        },
        coords={"mode": sel, "node": np.arange(rotor.n_nodes), "dof": list(DOFS),
                "z": ("node", rotor.node_z, {"units": "m"})},
    )
    ds.attrs.update(_attrs(rotor, model, speed_rpm=speed, n_modes=n_modes,
                           modes=[int(m) for m in sel]))
    ds.attrs["speed_rpm"] = speed
    ds.attrs["normalisation"] = ("largest translation of the mode's kind (u, v for lateral, w for axial, "
                                 "theta_z for torsional) = 1 + 0j")
    return ds


# ---------------------------------------------------------------------------------------------
# critical speeds
def _check_harmonic(harmonic):
    if isinstance(harmonic, bool) or not isinstance(harmonic, (int, float, np.integer, np.floating)) \
            or not math.isfinite(harmonic) or harmonic <= 0:
        raise ValueError(f"harmonic must be a positive number (1 for 1X, 2 for 2X, ...), got {harmonic!r}")
    return float(harmonic)


def _check_range(speed_range_rpm):
    try:
        lo, hi = (float(x) for x in speed_range_rpm)
    except (TypeError, ValueError):
        raise ValueError(f"speed_range_rpm must be a pair (min, max) [rpm], got {speed_range_rpm!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or hi <= lo:
        raise ValueError(f"speed_range_rpm must be (min, max) with 0 <= min < max, got {speed_range_rpm!r}")
    return lo, hi


_WHIRLS = (None, "forward", "backward", "none")


def critical_speeds(rotor: Rotor, speed_range_rpm=(0.0, 45000.0), harmonic=1, *, n_modes: int = 8,
                    n_speeds: int = 91, whirl=None, damped: bool = True, xtol_rpm: float = 1e-6,
                    method: str = "tracked") -> xr.Dataset:
    """Speeds where a tracked mode's frequency equals harmonic × running speed.

    Roots of f_mode(Ω) − harmonic·Ω/60 are bracketed on the Campbell curves of the lowest
    n_modes modes (fewer when the model has fewer; n_speeds speeds over
    the range) and refined with scipy.optimize.brentq on the re-solved eigenproblem. All kinds
    and both whirls are reported and labelled (`whirl` filters: "forward", "backward", "none").
    Dataset dim (critical,), sorted by speed: speed_rpm, frequency_hz, whirl, kind, mode,
    harmonic, damping_ratio.

    ``method="undamped"`` instead solves the undamped synchronous eigenproblem
    K x = Ω² (h² M − i h G) x directly (no tracking, no range sweep: fast, exact for C = 0);
    its `mode` is then −1 (not a tracked Campbell curve) and damping_ratio 0.
    """
    _check_rotor(rotor)
    n_modes = _check_n_modes(n_modes, rotor, clamp=True)
    h = _check_harmonic(harmonic)
    lo, hi = _check_range(speed_range_rpm)
    if isinstance(n_speeds, bool) or not isinstance(n_speeds, (int, np.integer)) or n_speeds < 2:
        raise ValueError(f"n_speeds must be an integer >= 2, got {n_speeds!r}")
    if whirl not in _WHIRLS:
        raise ValueError(f"whirl must be one of {_WHIRLS}, got {whirl!r}")
    if method not in ("tracked", "undamped"):
        raise ValueError(f"method must be 'tracked' or 'undamped', got {method!r}")
    if method == "undamped":
        model = LinearModel(rotor, damped=False)
        return _critical_undamped(model, (lo, hi), h, whirl)
    model = LinearModel(rotor, damped=damped)
    speeds = np.linspace(lo, hi, int(n_speeds))
    return _critical(model, speeds, n_modes, h, whirl, xtol_rpm)


def _critical_dataset(rows, h):
    n = len(rows)
    lam = np.array([r[1] for r in rows], dtype=complex)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = -lam.real / np.abs(lam) if n else np.zeros(0)
    return xr.Dataset(
        {
            "speed_rpm": ("critical", np.array([r[0] for r in rows], float), {"units": "rpm"}),
            "frequency_hz": ("critical", lam.imag / (2 * math.pi), {"units": "Hz"}),
            "whirl": ("critical", np.array([str(r[2]) for r in rows] if n else [], dtype="<U8")),
            "kind": ("critical", np.array([str(r[3]) for r in rows] if n else [], dtype="<U9")),
            "mode": ("critical", np.array([r[4] for r in rows], dtype=int)),
            "harmonic": ("critical", np.full(n, h)),
            "damping_ratio": ("critical", zeta, {"units": "1"}),
        },
        coords={"critical": np.arange(n)},
    )


def _critical_undamped(model, speed_range, h, whirl):
    om, modes = model.synchronous(h)
    w, kd, _ = model.classify(modes)
    rpm = om / RPM
    rows = [(rpm[j], modes.eigenvalue[j], w[j], kd[j], -1) for j in range(len(om))
            if speed_range[0] <= rpm[j] <= speed_range[1] and (whirl is None or w[j] == whirl)]
    ds = _critical_dataset(rows, h)
    ds.attrs.update(_attrs(model.rotor, model, speed_range_rpm=list(map(float, speed_range)), harmonic=h,
                           whirl=whirl, method="undamped", rotor=model.rotor.name))
    ds.attrs["root_finding"] = "undamped synchronous eigenproblem K x = Omega^2 (h^2 M - i h G) x"
    ds.attrs["harmonic"] = h
    return ds


def _critical(model, speeds, n_modes, h, whirl, xtol_rpm=1e-6, tracked=None):
    rotor = model.rotor
    tr = tracked if tracked is not None else track(model, speeds, n_modes + TRACK_MARGIN, keep_vectors=True)
    n_modes = min(n_modes, tr.eigenvalue.shape[1])     # "at most n_modes" curves
    f = tr.frequency_hz[:, :n_modes]
    g = f - h * speeds[:, None] / 60.0
    rows = []
    for k in range(n_modes):
        for i in range(len(speeds) - 1):
            ga, gb = g[i, k], g[i + 1, k]
            if not (np.isfinite(ga) and np.isfinite(gb)):
                continue
            if ga == 0.0:
                root = speeds[i]
                found = _at(model, tr, k, i, root)
            elif ga * gb < 0:
                root, found = _refine(model, tr, k, i, speeds, h, xtol_rpm)
            else:
                continue
            lam, w, kd = found
            rows.append((root, lam, w, kd, k))
        if g.shape[0] and np.isfinite(g[-1, k]) and g[-1, k] == 0.0:
            rows.append((speeds[-1], *_at(model, tr, k, len(speeds) - 1, speeds[-1]), k))
    rows.sort(key=lambda r: r[0])
    if whirl is not None:
        rows = [r for r in rows if r[2] == whirl]
    ds = _critical_dataset(rows, h)
    ds.attrs.update(_attrs(rotor, model, speed_range_rpm=[float(speeds[0]), float(speeds[-1])], harmonic=h,
                           n_modes=n_modes, n_speeds=len(speeds), whirl=whirl, rotor=rotor.name))
    ds.attrs["root_finding"] = ("sign changes of f_mode - harmonic*speed/60 on the tracked Campbell curves, "
                                "refined by scipy.optimize.brentq on the re-solved eigenproblem")
    ds.attrs["harmonic"] = h
    return ds


def _pick(model, cand: Modes, ref_vec, f_ref, block):
    """The candidate continuing a reference mode: best MAC + frequency proximity, same block."""
    if len(cand) == 0:
        return None
    mac = model.mac(ref_vec[:, None], cand.vectors)[0]
    cost = (1 - mac) + FREQ_WEIGHT * np.abs(cand.frequency_hz - f_ref) / max(abs(f_ref), 1e-12)
    cost = np.where(cand.block == block, cost, np.inf)
    j = int(np.argmin(cost))
    return None if not np.isfinite(cost[j]) else j


def _at(model, tr, k, i, speed):
    cand = model.solve(speed * RPM, tr.eigenvalue.shape[1] + TRACK_MARGIN, blocks=(int(tr.block[k]),))
    j = _pick(model, cand, tr.vectors[i, :, k], tr.frequency_hz[i, k], tr.block[k])
    mode = cand.take([j])
    w, kd, _ = model.classify(mode)
    return mode.eigenvalue[0], w[0], kd[0]


def _refine(model, tr, k, i, speeds, h, xtol_rpm):
    sa, sb = speeds[i], speeds[i + 1]
    fa, fb = tr.frequency_hz[i, k], tr.frequency_hz[i + 1, k]
    va, vb = tr.vectors[i, :, k], tr.vectors[i + 1, :, k]
    block = tr.block[k]
    n_want = tr.eigenvalue.shape[1] + TRACK_MARGIN
    cache = {}

    def solve(s):
        if s not in cache:
            cand = model.solve(s * RPM, n_want, blocks=(int(block),))
            t = (s - sa) / (sb - sa)
            ref = va if t <= 0.5 else vb
            j = _pick(model, cand, ref, fa + t * (fb - fa), block)
            cache[s] = cand.take([j])
        return cache[s]

    def fun(s):
        return solve(s).frequency_hz[0] - h * s / 60.0

    ga, gb = fa - h * sa / 60.0, fb - h * sb / 60.0
    # brentq needs the end values of the same function: re-evaluate (cheap, and consistent).
    try:
        root = opt.brentq(fun, sa, sb, xtol=xtol_rpm, rtol=4 * np.finfo(float).eps, maxiter=200)
    except ValueError:
        # The re-solved ends disagree in sign with the tracked ones (a crossing at an end point):
        root = sa - ga * (sb - sa) / (gb - ga)
    mode = solve(root)
    w, kd, _ = model.classify(mode)
    return root, (mode.eigenvalue[0], w[0], kd[0])


# ---------------------------------------------------------------------------------------------
# critical speed map
def critical_speed_map(rotor: Rotor, stiffness_range=(1e5, 1e9), n_stiffness: int = 30, *, n_modes: int = 4,
                       bearings=None, harmonic: float = 1.0) -> xr.Dataset:
    """Undamped forward critical speeds against bearing stiffness (kxx = kyy = value, log-spaced).

    For each stiffness the speeds Ω with a natural frequency h·Ω/2π are the eigenvalues of the
    Hermitian pencil K x = Ω² (h² M − i h G) x (the undamped model with q = x e^{i h Ω t}); the
    n_modes lowest forward-whirling lateral ones are returned. `bearings` selects bearing
    indices (default: all). Dims (bearing_stiffness, mode): speed_rpm, frequency_hz, kind.
    """
    _check_rotor(rotor)
    n_modes = _check_n_modes(n_modes, rotor, clamp=True)
    h = _check_harmonic(harmonic)
    try:
        k_lo, k_hi = (float(x) for x in stiffness_range)
    except (TypeError, ValueError):
        raise ValueError(f"stiffness_range must be a pair (min, max) [N/m], got {stiffness_range!r}") from None
    if not (0 < k_lo < k_hi and math.isfinite(k_hi)):
        raise ValueError(f"stiffness_range must be (min, max) with 0 < min < max, got {stiffness_range!r}")
    if isinstance(n_stiffness, bool) or not isinstance(n_stiffness, (int, np.integer)) or n_stiffness < 1:
        raise ValueError(f"n_stiffness must be a positive integer, got {n_stiffness!r}")
    if not rotor.bearings:
        raise ValueError("the rotor has no bearing to vary")
    idx = list(range(len(rotor.bearings))) if bearings is None else [int(b) for b in np.atleast_1d(bearings)]
    for b in idx:
        if not 0 <= b < len(rotor.bearings):
            raise ValueError(f"bearing index {b} is not in [0, {len(rotor.bearings) - 1}]")
    ks = np.geomspace(k_lo, k_hi, int(n_stiffness)) if n_stiffness > 1 else np.array([k_lo])
    speed = np.full((len(ks), n_modes), np.nan)
    kind = np.full((len(ks), n_modes), "", dtype=object)
    for i, kv in enumerate(ks):
        bs = list(rotor.bearings)
        for b in idx:
            bs[b] = _replace(bs[b], kxx=float(kv), kyy=float(kv))
        model = LinearModel(rotor.replace(bearings=tuple(bs)), damped=False)
        om, modes = model.synchronous(h)
        if len(om) == 0:
            continue
        w, kd, _ = model.classify(modes)
        sel = np.flatnonzero((w == "forward") & (kd == "lateral"))[:n_modes]
        speed[i, :len(sel)] = om[sel] / RPM
        kind[i, :len(sel)] = "lateral"
    model0 = LinearModel(rotor, damped=False)
    ds = xr.Dataset(
        {
            "speed_rpm": (("bearing_stiffness", "mode"), speed, {"units": "rpm",
                                                                 "long_name": "undamped forward critical speed"}),
            "frequency_hz": (("bearing_stiffness", "mode"), h * speed / 60.0, {"units": "Hz"}),
            "kind": (("bearing_stiffness", "mode"), kind.astype(str)),
        },
        coords={"bearing_stiffness": ("bearing_stiffness", ks, {"units": "N/m"}), "mode": np.arange(n_modes)},
    )
    ds.attrs.update(_attrs(rotor, model0, stiffness_range=[k_lo, k_hi], n_stiffness=int(n_stiffness),
                           n_modes=n_modes, bearings=idx, harmonic=h, rotor=rotor.name))
    ds.attrs["method"] = ("undamped synchronous eigenproblem K x = Omega^2 (h^2 M - i h G) x for each bearing "
                          "stiffness (kxx = kyy = value on the chosen bearings); forward lateral roots")
    return ds
