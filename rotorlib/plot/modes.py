"""Mode shape plot (Dataset of `rl.mode_shapes` in, Axes out)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.axes import Axes

__all__ = ["plot_mode_shape", "orbit_axes"]


def orbit_axes(u: np.ndarray, v: np.ndarray):
    """Semi-major and semi-minor axes of the orbits of complex amplitudes (u, v), and the signed ratio.

    The forward (co-rotating) circle has radius |u + i v|/2, the backward one |u − i v|/2:
    semi-major = sum, semi-minor = |difference|, sign +1 forward, −1 backward.
    """
    fwd = np.abs(u + 1j * v) / 2.0
    bwd = np.abs(u - 1j * v) / 2.0
    return fwd + bwd, np.abs(fwd - bwd), np.sign(fwd - bwd)


def plot_mode_shape(shapes: xr.Dataset, mode: int, ax: Axes | None = None, *, n_orbits: int = 6) -> Axes:
    """Deflection of one mode along the shaft axis z.

    Lateral (and mixed) modes: Re u and Re v at phase 0, the orbit envelope (± semi-major axis,
    shaded) and small orbit ellipses at a few nodes with an arrow-like marker of the whirl
    direction; torsional modes: θz; axial modes: w. Returns the Axes.
    """
    if not isinstance(shapes, xr.Dataset) or "shape_real" not in shapes:
        raise TypeError("plot_mode_shape expects the Dataset of rl.mode_shapes")
    modes = list(np.asarray(shapes["mode"].values))
    if mode not in modes:
        raise ValueError(f"mode {mode!r} is not in the dataset (modes {modes})")
    if ax is None:
        _, ax = plt.subplots(figsize=(7.0, 3.5), layout="constrained")
    s = shapes.sel(mode=mode)
    z = np.asarray(shapes["z"].values if "z" in shapes else shapes["node"].values, float)
    shape = s["shape_real"].values + 1j * s["shape_imag"].values   # (node, dof)
    dofs = [str(d) for d in shapes["dof"].values]
    kind = str(s["kind"].values) if "kind" in s else "lateral"
    whirl = str(s["whirl"].values) if "whirl" in s else ""
    f = float(s["frequency_hz"]) if "frequency_hz" in s else float("nan")
    if kind == "torsional":
        ax.plot(z, shape[:, dofs.index("theta_z")].real, "o-", label=r"$\theta_z$")
        ax.set_ylabel("rotation [normalised]")
    elif kind == "axial":
        ax.plot(z, shape[:, dofs.index("w")].real, "o-", label="w")
        ax.set_ylabel("axial displacement [normalised]")
    else:
        u = shape[:, dofs.index("u")]
        v = shape[:, dofs.index("v")]
        major, minor, _ = orbit_axes(u, v)
        ax.fill_between(z, -major, major, color="C0", alpha=0.12, label="orbit envelope")
        ax.plot(z, u.real, "o-", color="C0", label="u (phase 0)")
        ax.plot(z, v.real, "s--", color="C1", label="v (phase 0)")
        # Orbit hint: small ellipses at a few nodes, drawn in data units around the axis.
        if n_orbits and len(z) > 1 and np.max(major) > 0:
            idx = np.unique(np.linspace(0, len(z) - 1, min(n_orbits, len(z))).round().astype(int))
            span = z.max() - z.min() if z.max() > z.min() else 1.0
            rx = 0.03 * span / np.max(major)
            t = np.linspace(0, 2 * np.pi, 49)
            for i in idx:
                x = (u[i] * np.exp(1j * t)).real
                y = (v[i] * np.exp(1j * t)).real
                ax.plot(z[i] + rx * x, y, color="0.4", linewidth=0.8)
                ax.plot([z[i] + rx * x[0]], [y[0]], marker="o", markersize=2.5, color="0.2")
        ax.set_ylabel("lateral deflection [normalised]")
    ax.axhline(0.0, color="0.6", linewidth=0.6)
    ax.set_xlabel("z [m]")
    speed = shapes.attrs.get("speed_rpm", None)
    at = f" at {float(speed):,.0f} rpm" if speed is not None else ""
    ax.set_title(f"mode {mode}: {f:.2f} Hz, {whirl} {kind}{at}")
    ax.legend(fontsize=8, loc="best")
    ax.grid(True, alpha=0.3)
    return ax
