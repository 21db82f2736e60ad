"""Time-frequency analysis of (torsional) vibration signals: spectrograms, order maps, line tracking."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from types import MappingProxyType

import numpy as np
import scipy.signal
import xarray as xr

__all__ = [
    "DEFAULT_LINES",
    "line_frequency_hz",
    "order_map",
    "spectrogram",
    "track_components",
]

# Lines expected in the torsional deformation of an elastic coupling during a run-up:
# running frequency fu, its harmonics and the modulation side bands fu ± fb of the
# first bending natural frequency fb (154 Hz for the reference rotor).
DEFAULT_LINES: Mapping[str, int | float | tuple[float, float]] = MappingProxyType(
    {"fu": 1, "2fu": 2, "4fu": 4, "fu-fb1": (1, -154.0), "fu+fb1": (1, 154.0)}
)

# Relative tolerance on the sample spacing below which a time axis counts as uniform.
_UNIFORM_RTOL = 1e-5
# Guard bins on each side of a line band excluded from the noise-floor estimate: the
# Hann main lobe spans ±2 bins, so leakage just outside the band would bias the floor.
_GUARD_BINS = 2
# Minimum number of neighbourhood bins needed to call a noise-floor estimate valid.
_MIN_FLOOR_BINS = 3


# --------------------------------------------------------------------------- helpers


def _time_series(signal: xr.DataArray, what: str) -> tuple[np.ndarray, np.ndarray]:
    """Validated (time [s], values) of a 1-D DataArray with a `time` coordinate."""
    if not isinstance(signal, xr.DataArray):
        raise ValueError(f"{what} must be an xarray.DataArray, got {type(signal).__name__}")
    if "time" not in signal.coords:
        raise ValueError(f"{what} has no 'time' coordinate (expected time in seconds)")
    da = signal.squeeze(drop=True) if signal.ndim > 1 else signal
    if da.ndim != 1:
        raise ValueError(
            f"{what} must be 1-D along time; select the other dims first "
            f"(got dims {tuple(signal.dims)} with shape {signal.shape})"
        )
    tc = da.coords["time"] if "time" in da.coords else signal.coords["time"]
    if tc.ndim != 1 or tc.dims[0] != da.dims[0]:
        raise ValueError(f"{what}: 'time' coordinate must be 1-D along the signal's dimension")
    t = np.asarray(tc.values)
    if t.dtype.kind == "m":  # timedelta → seconds
        t = t / np.timedelta64(1, "s")
    elif t.dtype.kind not in "iuf":
        raise ValueError(f"{what}: 'time' coordinate must be numeric seconds, got dtype {t.dtype}")
    t = t.astype(float)
    x = np.asarray(da.values, dtype=float)
    if t.size < 2:
        raise ValueError(f"{what} needs at least 2 samples, got {t.size}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"{what}: 'time' coordinate contains NaN or inf")
    if np.any(np.diff(t) <= 0.0):
        raise ValueError(f"{what}: 'time' coordinate must be strictly increasing (non-increasing time found)")
    if not np.all(np.isfinite(x)):
        n_bad = int(np.count_nonzero(~np.isfinite(x)))
        raise ValueError(f"{what} contains NaN or inf ({n_bad} non-finite samples); clean or interpolate first")
    return t, x


def _check_overlap(overlap: float) -> float:
    """Validated overlap fraction [-]."""
    overlap = float(overlap)
    if not (0.0 <= overlap < 1.0):
        raise ValueError(f"overlap must be in [0, 1), got {overlap}")
    return overlap


def _detrend_arg(detrend) -> tuple[str | Callable | None, str]:
    """ShortTimeFFT detrend argument and its netCDF-safe name."""
    if detrend is None or detrend is False or (isinstance(detrend, str) and detrend.lower() == "none"):
        return None, "none"
    if isinstance(detrend, str):
        if detrend not in ("constant", "linear"):
            raise ValueError(f"detrend must be 'constant', 'linear', None or a callable, got {detrend!r}")
        return detrend, detrend
    if callable(detrend):
        return detrend, getattr(detrend, "__name__", "callable")
    raise ValueError(f"detrend must be 'constant', 'linear', None or a callable, got {detrend!r}")


def _stft_power(
    x: np.ndarray,
    fs: float,
    nperseg: int,
    noverlap: int,
    window,
    detrend,
    scaling: str,
) -> dict:
    """One-sided STFT power of full windows only, with window metadata."""
    if scaling not in ("density", "spectrum"):
        raise ValueError(f"scaling must be 'density' or 'spectrum', got {scaling!r}")
    hop = nperseg - noverlap
    # Periodic (DFT-even) window, the usual choice for spectral analysis (as scipy.signal.spectrogram).
    sft = scipy.signal.ShortTimeFFT.from_window(
        window,
        fs,
        nperseg,
        noverlap,
        symmetric_win=False,
        fft_mode="onesided",
        scale_to="psd" if scaling == "density" else "magnitude",
    )
    # k_offset = m_num_mid makes slice p cover samples [p·hop, p·hop + nperseg): only full
    # windows, no zero padding at the borders (padding would bias the power low).
    n_win = (x.size - nperseg) // hop + 1
    p = sft.spectrogram(x, detr=detrend, p0=0, p1=n_win, k_offset=sft.m_num_mid).T.copy()
    # One-sided: fold negative-frequency power onto positive bins (not DC, not Nyquist for even nfft).
    if sft.mfft % 2 == 0:
        p[:, 1:-1] *= 2.0
    else:
        p[:, 1:] *= 2.0
    w = sft.win
    enbw_bins = float(nperseg * np.sum(w**2) / np.sum(w) ** 2)
    starts = np.arange(n_win) * hop
    return {
        "f": np.asarray(sft.f, dtype=float),
        "power": p,
        "starts": starts,
        "centre": int(sft.m_num_mid),  # sample index of the window centre within a window
        "hop": hop,
        "nfft": int(sft.mfft),
        "enbw_bins": enbw_bins,
        "enbw": enbw_bins * fs / nperseg,
        "nyquist_bin": sft.mfft % 2 == 0,
    }


def _to_db(power: np.ndarray, reference: float, floor_db: float) -> np.ndarray:
    """10·log10(power/reference) floored at floor_db [dB]."""
    floor = 10.0 ** (floor_db / 10.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return 10.0 * np.log10(np.maximum(power / reference, floor))


def _power_units(signal_units: str, scaling: str, per: str = "Hz") -> str:
    """Units string of the power variable."""
    u = f"({signal_units})^2" if signal_units not in ("", "1") else "1"
    return f"{u}/{per}" if scaling == "density" else u


def _parse_line(name, spec) -> tuple[float, float]:
    """(harmonic k, offset [Hz]) of one line specification."""
    if isinstance(spec, (tuple, list)) and len(spec) == 2:
        k, off = spec
    elif isinstance(spec, (int, float, np.integer, np.floating)) and not isinstance(spec, bool):
        k, off = spec, 0.0
    else:
        raise ValueError(f"line {name!r}: expected harmonic k or tuple (k, offset_hz), got {spec!r}")
    k, off = float(k), float(off)
    if not (math.isfinite(k) and math.isfinite(off)):
        raise ValueError(f"line {name!r}: harmonic and offset must be finite, got {spec!r}")
    return k, off


def line_frequency_hz(running_frequency_hz, line) -> np.ndarray:
    """Frequency |k·fu + offset| of a line given fu [Hz]; negative frequencies fold to positive."""
    k, off = _parse_line("line", line)
    return np.abs(k * np.asarray(running_frequency_hz, dtype=float) + off)


def _on_time(values, t_target: np.ndarray, what: str) -> np.ndarray:
    """Values (DataArray over time, scalar or array on t_target) interpolated onto t_target; NaN outside."""
    if isinstance(values, xr.DataArray):
        if values.ndim == 0:
            return np.full(t_target.shape, float(values))
        t, v = _time_series_lenient(values, what)
        return np.interp(t_target, t, v, left=np.nan, right=np.nan)
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 0:
        return np.full(t_target.shape, float(arr))
    if arr.shape != t_target.shape:
        raise ValueError(
            f"{what}: array of shape {arr.shape} does not match the {t_target.size} spectrogram times; "
            "pass a DataArray with a 'time' coordinate instead"
        )
    return arr.copy()


def _time_series_lenient(da: xr.DataArray, what: str) -> tuple[np.ndarray, np.ndarray]:
    """(time [s], values) of a 1-D DataArray; NaN values allowed (they propagate)."""
    if "time" not in da.coords:
        raise ValueError(f"{what} has no 'time' coordinate")
    da = da.squeeze(drop=True) if da.ndim > 1 else da
    if da.ndim != 1:
        raise ValueError(f"{what} must be 1-D along time, got dims {tuple(da.dims)}")
    t = np.asarray(da.coords["time"].values)
    if t.dtype.kind == "m":
        t = t / np.timedelta64(1, "s")
    t = t.astype(float)
    if np.any(np.diff(t) <= 0.0):
        raise ValueError(f"{what}: 'time' coordinate must be strictly increasing")
    return t, np.asarray(da.values, dtype=float)


# --------------------------------------------------------------------------- spectrogram


def spectrogram(
    signal: xr.DataArray,
    window_s: float,
    overlap: float = 0.75,
    *,
    window="hann",
    detrend="constant",
    scaling: str = "density",
    max_frequency_hz: float | None = None,
    dt: float | None = None,
    reference: float = 1.0,
    floor_db: float = -300.0,
) -> xr.Dataset:
    """One-sided STFT power spectrogram of a signal on a `time` coordinate [unit²/Hz or unit²].

    Method: the signal (resampled by linear interpolation onto a uniform grid of step
    `dt` [s], default the median spacing, if its time axis is non-uniform or `dt` is given)
    is cut into windows of ``nperseg = round(window_s·fs)`` samples overlapping by
    ``noverlap = round(overlap·nperseg)``; only full windows are used. Each window is
    detrended (`detrend`: "constant" removes the mean, "linear" a straight line, None
    nothing), multiplied by the periodic `window` (any scipy.signal.get_window spec) and
    FFT'd with ``scipy.signal.ShortTimeFFT``. Powers are one-sided: bins other than DC
    (and Nyquist for even nperseg) are doubled.

    Scaling: "density" gives a PSD ``2|X|²/(fs·Σw²)`` [unit²/Hz], so Σ power·df equals
    the window-weighted mean square (≈ variance with constant detrend); "spectrum" gives
    a power spectrum ``2|X|²/(Σw)²`` [unit²], so a bin-centred sine of amplitude A shows
    a peak of A²/2. The two differ by the equivalent noise bandwidth
    ``ENBW = fs·Σw²/(Σw)²`` [Hz] (1.5 bins for Hann), stored as attrs enbw_hz/enbw_bins.

    Returns a Dataset on dims (time, frequency_hz): `power`, and
    ``power_db = 10·log10(max(power/reference, 10^(floor_db/10)))`` [dB re `reference`
    (unit²/Hz or unit²)]; the floor avoids -inf for zero power. `time` holds the window
    centres [s] (sample nperseg//2 of each window, as scipy.signal.spectrogram).
    Linear interpolation attenuates content close to the Nyquist frequency of the new grid.
    """
    t, x = _time_series(signal, "signal")
    window_s = float(window_s)
    if not (math.isfinite(window_s) and window_s > 0.0):
        raise ValueError(f"window_s must be a positive window length [s], got {window_s}")
    overlap = _check_overlap(overlap)
    detr, detrend_name = _detrend_arg(detrend)
    if scaling not in ("density", "spectrum"):
        raise ValueError(f"scaling must be 'density' or 'spectrum', got {scaling!r}")
    if not (math.isfinite(reference) and reference > 0.0):
        raise ValueError(f"reference must be positive, got {reference}")
    if max_frequency_hz is not None and not max_frequency_hz > 0.0:
        raise ValueError(f"max_frequency_hz must be positive, got {max_frequency_hz}")

    spacing = np.diff(t)
    dt_med = float(np.median(spacing))
    uniform = bool(np.max(np.abs(spacing - dt_med)) <= _UNIFORM_RTOL * dt_med)
    if dt is not None:
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be a positive sample spacing [s], got {dt}")
    resampled = (not uniform) or (dt is not None and abs(dt - dt_med) > _UNIFORM_RTOL * dt_med)
    if resampled:
        dt_use = dt if dt is not None else dt_med
        n_new = int(math.floor((t[-1] - t[0]) / dt_use * (1.0 + 1e-12))) + 1
        t_u = t[0] + dt_use * np.arange(n_new)
        x = np.interp(t_u, t, x)
        t = t_u
    else:
        dt_use = (t[-1] - t[0]) / (t.size - 1)  # mean spacing: more accurate than any single diff
    fs = 1.0 / dt_use

    nperseg = int(round(window_s * fs))
    duration = t.size * dt_use
    if nperseg > t.size:
        raise ValueError(
            f"window_s = {window_s} s ({nperseg} samples) is longer than the signal "
            f"({duration:.6g} s, {t.size} samples)"
        )
    if nperseg < 4:
        raise ValueError(f"window_s = {window_s} s gives only {nperseg} samples at fs = {fs:.6g} Hz; need >= 4")
    noverlap = min(int(round(overlap * nperseg)), nperseg - 1)

    r = _stft_power(x, fs, nperseg, noverlap, window, detr, scaling)
    f, p = r["f"], r["power"]
    if max_frequency_hz is not None:
        keep = f <= max_frequency_hz * (1.0 + 1e-12)
        f, p = f[keep], p[:, keep]
    t_c = t[0] + (r["starts"] + r["centre"]) * dt_use

    signal_units = str(signal.attrs.get("units", "1"))
    units = _power_units(signal_units, scaling)
    ds = xr.Dataset(
        {
            "power": (("time", "frequency_hz"), p, {"units": units, "long_name": f"power {scaling}"}),
            "power_db": (
                ("time", "frequency_hz"),
                _to_db(p, reference, floor_db),
                {"units": "dB", "long_name": f"power {scaling} re {reference:g} {units}"},
            ),
        },
        coords={
            "time": ("time", t_c, {"units": "s", "long_name": "window centre time"}),
            "frequency_hz": ("frequency_hz", f, {"units": "Hz", "long_name": "frequency"}),
        },
        attrs={
            "window": str(window),
            "window_s": float(window_s),
            "window_s_actual": float(nperseg * dt_use),
            "overlap": float(overlap),
            "nperseg": int(nperseg),
            "noverlap": int(noverlap),
            "hop": int(r["hop"]),
            "nfft": int(r["nfft"]),
            "fs_hz": float(fs),
            "df_hz": float(fs / r["nfft"]),
            "scaling": scaling,
            "detrend": detrend_name,
            "one_sided": 1,
            "enbw_hz": float(r["enbw"]),
            "enbw_bins": float(r["enbw_bins"]),
            "resampled": int(resampled),
            "resampling": "linear interpolation onto uniform dt_s grid" if resampled else "none",
            "dt_s": float(dt_use),
            "units": units,
            "signal_units": signal_units,
            "signal_name": str(signal.name) if signal.name is not None else "",
            "power_db_reference": float(reference),
            "power_db_reference_units": units,
            "power_db_floor_db": float(floor_db),
            "max_frequency_hz": float(max_frequency_hz) if max_frequency_hz is not None else float(f[-1]),
        },
    )
    return ds


# --------------------------------------------------------------------------- order tracking


def order_map(
    signal: xr.DataArray,
    angle: xr.DataArray,
    *,
    revolutions_per_window: float = 16,
    overlap: float = 0.75,
    samples_per_revolution: int = 64,
    max_order: float | None = None,
    window="hann",
    detrend="constant",
    scaling: str = "density",
    reference: float = 1.0,
    floor_db: float = -300.0,
) -> xr.Dataset:
    """Computed order tracking: STFT of the signal resampled at uniform shaft angle [unit²/order].

    The signal is linearly interpolated onto angle increments 2π/samples_per_revolution
    [rad] of `angle` (rotation [rad], strictly increasing, on the signal's time
    coordinate) and analysed like :func:`spectrogram` with revolutions as the "time"
    unit, so the frequency axis is in orders (cycles per revolution) and a k·fu chirp is a
    constant line at order k. Order resolution is 1/revolutions_per_window. No
    anti-alias filter is applied: content above samples_per_revolution/2 orders aliases.

    Returns dims (time, order): `power` ("density": [unit²/order], "spectrum": [unit²])
    and `power_db` [dB re reference]; coordinates `time` (time of the window-centre angle
    [s]), `speed_rpm` (mean speed Δφ/Δt over each window [rpm]) and `revolution`
    (window-centre angle / 2π [-]).
    """
    t, x = _time_series(signal, "signal")
    if not isinstance(angle, xr.DataArray):
        raise ValueError(f"angle must be an xarray.DataArray, got {type(angle).__name__}")
    ta, phi = _time_series(angle, "angle")
    if ta.size != t.size:
        raise ValueError(f"signal and angle must have the same length, got {t.size} and {ta.size}")
    if not np.allclose(ta, t, rtol=0.0, atol=1e-9 * max(abs(t[-1] - t[0]), 1e-300)):
        raise ValueError("signal and angle must share the same time coordinate")
    if np.any(np.diff(phi) <= 0.0):
        raise ValueError("angle must be strictly increasing (monotonic forward rotation) [rad]")
    overlap = _check_overlap(overlap)
    revolutions_per_window = float(revolutions_per_window)
    if not (math.isfinite(revolutions_per_window) and revolutions_per_window > 0.0):
        raise ValueError(f"revolutions_per_window must be positive, got {revolutions_per_window}")
    if int(samples_per_revolution) != samples_per_revolution or samples_per_revolution < 4:
        raise ValueError(f"samples_per_revolution must be an integer >= 4, got {samples_per_revolution}")
    samples_per_revolution = int(samples_per_revolution)
    if max_order is not None and not max_order > 0.0:
        raise ValueError(f"max_order must be positive, got {max_order}")
    detr, detrend_name = _detrend_arg(detrend)

    dphi = 2.0 * np.pi / samples_per_revolution
    n_ang = int(math.floor((phi[-1] - phi[0]) / dphi * (1.0 + 1e-12))) + 1
    phi_u = phi[0] + dphi * np.arange(n_ang)
    x_u = np.interp(phi_u, phi, x)
    t_u = np.interp(phi_u, phi, t)  # time at which the shaft reaches each angle sample

    nperseg = int(round(revolutions_per_window * samples_per_revolution))
    total_rev = (phi[-1] - phi[0]) / (2.0 * np.pi)
    if nperseg > n_ang:
        raise ValueError(
            f"revolutions_per_window = {revolutions_per_window:g} is longer than the signal "
            f"({total_rev:.6g} revolutions)"
        )
    if nperseg < 4:
        raise ValueError(f"window of {nperseg} angle samples is too short; need >= 4")
    noverlap = min(int(round(overlap * nperseg)), nperseg - 1)

    r = _stft_power(x_u, float(samples_per_revolution), nperseg, noverlap, window, detr, scaling)
    orders, p = r["f"], r["power"]
    if max_order is not None:
        keep = orders <= max_order * (1.0 + 1e-12)
        orders, p = orders[keep], p[:, keep]
    starts = r["starts"]
    ends = starts + nperseg - 1
    centres = starts + r["centre"]
    speed_rpm = (ends - starts) * dphi / (t_u[ends] - t_u[starts]) * 60.0 / (2.0 * np.pi)

    signal_units = str(signal.attrs.get("units", "1"))
    units = _power_units(signal_units, scaling, per="order")
    return xr.Dataset(
        {
            "power": (("time", "order"), p, {"units": units, "long_name": f"power {scaling} in orders"}),
            "power_db": (
                ("time", "order"),
                _to_db(p, reference, floor_db),
                {"units": "dB", "long_name": f"power {scaling} re {reference:g} {units}"},
            ),
        },
        coords={
            "time": ("time", t_u[centres], {"units": "s", "long_name": "time of window-centre angle"}),
            "order": ("order", orders, {"units": "1", "long_name": "order (cycles per revolution)"}),
            "speed_rpm": ("time", speed_rpm, {"units": "rpm", "long_name": "mean speed in window"}),
            "revolution": ("time", phi_u[centres] / (2.0 * np.pi), {"units": "1", "long_name": "revolutions"}),
        },
        attrs={
            "window": str(window),
            "revolutions_per_window": float(revolutions_per_window),
            "overlap": float(overlap),
            "nperseg": int(nperseg),
            "noverlap": int(noverlap),
            "hop": int(r["hop"]),
            "samples_per_revolution": int(samples_per_revolution),
            "order_resolution": float(samples_per_revolution / r["nfft"]),
            "scaling": scaling,
            "detrend": detrend_name,
            "one_sided": 1,
            "enbw_orders": float(r["enbw"]),
            "enbw_bins": float(r["enbw_bins"]),
            "resampled": 1,
            "resampling": "linear interpolation onto uniform angle increments",
            "units": units,
            "signal_units": signal_units,
            "signal_name": str(signal.name) if signal.name is not None else "",
            "power_db_reference": float(reference),
            "power_db_reference_units": units,
            "power_db_floor_db": float(floor_db),
        },
    )


# --------------------------------------------------------------------------- line tracking


def track_components(
    spec: xr.Dataset,
    running_frequency_hz,
    lines: Mapping | None = None,
    *,
    half_width_bins: int = 1,
    floor_quantile: float = 0.5,
    floor_halfwidth_hz: float | None = None,
    threshold_db: float = 10.0,
    floor_bias_correction: bool = True,
) -> xr.Dataset:
    """Band power, amplitude, noise floor and SNR of predicted lines in a spectrogram [unit², unit, dB].

    `running_frequency_hz` (DataArray over time, interpolated onto spec.time, NaN outside
    its range; or a scalar; or an array on spec.time) gives fu [Hz]. `lines` maps a name to
    a harmonic k (line at k·fu) or (k, offset_hz) (line at |k·fu + offset_hz|); default
    :data:`DEFAULT_LINES`.

    Per time and line: `power` = Σ density·df over the bin nearest the line ± half_width_bins
    [unit²] (all the power of a Hann-windowed sine for half_width_bins ≥ 1, ≥ -0.1 dB);
    `amplitude` = sqrt(2·power) [unit] (equivalent sine amplitude, includes the noise in the
    band); `noise_floor` = noise density × band width [unit²], the density being the
    `floor_quantile` quantile of the bins within ±floor_halfwidth_hz (default 25 bins) of
    the line, excluding DC, Nyquist and every predicted line band ± 2 guard bins. With
    `floor_bias_correction` the quantile is divided by -ln(1 - q): STFT bins of Gaussian
    noise are exponentially (χ²₂) distributed, so this turns it into the mean density.
    `snr_db` = 10·log10(power/noise_floor); `present` = snr_db ≥ threshold_db (int8 0/1).
    Lines beyond the last frequency bin (Nyquist or max_frequency_hz) get NaN and present=0.
    """
    if not isinstance(spec, xr.Dataset) or "power" not in spec or "frequency_hz" not in spec.coords:
        raise ValueError("spec must be a spectrogram Dataset with 'power' on (time, frequency_hz)")
    if "time" not in spec.coords:
        raise ValueError("spec has no 'time' coordinate")
    lines = DEFAULT_LINES if lines is None else lines
    if not isinstance(lines, Mapping) or len(lines) == 0:
        raise ValueError("lines must be a non-empty mapping name -> k or (k, offset_hz)")
    parsed = {str(name): _parse_line(name, v) for name, v in lines.items()}
    half_width_bins = int(half_width_bins)
    if half_width_bins < 0:
        raise ValueError(f"half_width_bins must be >= 0, got {half_width_bins}")
    if not (0.0 < floor_quantile < 1.0):
        raise ValueError(f"floor_quantile must be in (0, 1), got {floor_quantile}")

    power = spec["power"].transpose("time", "frequency_hz").values.astype(float)
    f = np.asarray(spec["frequency_hz"].values, dtype=float)
    t = np.asarray(spec["time"].values, dtype=float)
    if f.size < 2:
        raise ValueError("spec needs at least 2 frequency bins")
    df = float(spec.attrs.get("df_hz", f[1] - f[0]))
    scaling = spec.attrs.get("scaling", "density")
    if scaling == "density":
        density = power
    elif scaling == "spectrum":
        # Power spectrum = density × ENBW [Hz]; convert so band sums give band power.
        density = power / float(spec.attrs["enbw_hz"])
    else:
        raise ValueError(f"spec.attrs['scaling'] must be 'density' or 'spectrum', got {scaling!r}")
    if floor_halfwidth_hz is None:
        floor_halfwidth_hz = 25.0 * df
    if not floor_halfwidth_hz > 0.0:
        raise ValueError(f"floor_halfwidth_hz must be positive, got {floor_halfwidth_hz}")

    fu = _on_time(running_frequency_hz, t, "running_frequency_hz")
    n_t, n_f = density.shape
    names = list(parsed)
    n_l = len(names)
    rows = np.arange(n_t)

    # Bin nearest each line; -1 marks a line outside the analysed band (or unknown fu).
    f_line = np.empty((n_t, n_l))
    centre = np.full((n_t, n_l), -1, dtype=int)
    for j, name in enumerate(names):
        k, off = parsed[name]
        fl = np.abs(k * fu + off)
        f_line[:, j] = fl
        ok = np.isfinite(fl) & (fl >= f[0] - 0.5 * df) & (fl <= f[-1] + 1e-9 * df)
        c = np.full(n_t, -1, dtype=int)
        c[ok] = np.clip(np.rint((fl[ok] - f[0]) / df).astype(int), 0, n_f - 1)
        centre[:, j] = c

    # Bins excluded from every noise-floor estimate: predicted line bands + guard, DC, Nyquist.
    excluded = np.zeros((n_t, n_f), dtype=bool)
    reach = half_width_bins + _GUARD_BINS
    for j in range(n_l):
        c = centre[:, j]
        ok = c >= 0
        for o in range(-reach, reach + 1):
            idx = c[ok] + o
            inb = (idx >= 0) & (idx < n_f)
            excluded[rows[ok][inb], idx[inb]] = True
    if f[0] == 0.0:
        excluded[:, 0] = True
    fs = spec.attrs.get("fs_hz")
    if fs is not None and abs(f[-1] - 0.5 * float(fs)) <= 1e-9 * float(fs):
        excluded[:, -1] = True

    band_off = np.arange(-half_width_bins, half_width_bins + 1)
    w_bins = int(math.floor(floor_halfwidth_hz / df))
    floor_off = np.arange(-w_bins, w_bins + 1)
    bias = -math.log1p(-floor_quantile) if floor_bias_correction else 1.0

    band_power = np.full((n_t, n_l), np.nan)
    noise_floor = np.full((n_t, n_l), np.nan)
    for j in range(n_l):
        c = centre[:, j]
        ok = c >= 0
        if not np.any(ok):
            continue
        r_ok = rows[ok]
        idx = c[ok, None] + band_off[None, :]
        inb = (idx >= 0) & (idx < n_f)
        vals = np.where(inb, density[r_ok[:, None], np.clip(idx, 0, n_f - 1)], 0.0)
        n_bins = inb.sum(axis=1)
        band_power[r_ok, j] = vals.sum(axis=1) * df

        # Local floor from the neighbourhood of this line, other lines' bands removed.
        nidx = c[ok, None] + floor_off[None, :]
        ninb = (nidx >= 0) & (nidx < n_f)
        nclip = np.clip(nidx, 0, n_f - 1)
        use = ninb & ~excluded[r_ok[:, None], nclip]
        nvals = np.where(use, density[r_ok[:, None], nclip], np.nan)
        enough = use.sum(axis=1) >= _MIN_FLOOR_BINS
        if np.any(enough):
            q = np.nanquantile(nvals[enough], floor_quantile, axis=1)
            noise_floor[r_ok[enough], j] = q / bias * n_bins[enough] * df

    with np.errstate(divide="ignore", invalid="ignore"):
        snr_db = 10.0 * np.log10(band_power / noise_floor)
    present = (np.nan_to_num(snr_db, nan=-np.inf) >= threshold_db).astype(np.int8)
    amplitude = np.sqrt(2.0 * band_power)

    signal_units = str(spec.attrs.get("signal_units", "1"))
    pu = _power_units(signal_units, "spectrum")
    dims = ("time", "component")
    return xr.Dataset(
        {
            "frequency_hz": (dims, f_line, {"units": "Hz", "long_name": "predicted line frequency"}),
            "power": (dims, band_power, {"units": pu, "long_name": "band power of the line"}),
            "amplitude": (dims, amplitude, {"units": signal_units, "long_name": "equivalent sine amplitude"}),
            "noise_floor": (dims, noise_floor, {"units": pu, "long_name": "noise power in the line band"}),
            "snr_db": (dims, snr_db, {"units": "dB", "long_name": "band power over noise floor"}),
            "present": (dims, present, {"units": "1", "long_name": f"snr_db >= {threshold_db:g} dB (0/1)"}),
        },
        coords={
            "time": ("time", t, {"units": "s"}),
            "component": ("component", np.array(names, dtype=object)),
            "harmonic": ("component", np.array([parsed[n][0] for n in names]), {"units": "1"}),
            "offset_hz": ("component", np.array([parsed[n][1] for n in names]), {"units": "Hz"}),
        },
        attrs={
            "half_width_bins": int(half_width_bins),
            "band_width_hz": float((2 * half_width_bins + 1) * df),
            "floor_quantile": float(floor_quantile),
            "floor_halfwidth_hz": float(floor_halfwidth_hz),
            "floor_guard_bins": int(_GUARD_BINS),
            "floor_bias_correction": int(bool(floor_bias_correction)),
            "threshold_db": float(threshold_db),
            "df_hz": float(df),
            "spec_scaling": str(scaling),
            "signal_units": signal_units,
            "units": pu,
        },
    )
