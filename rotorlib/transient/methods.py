"""Integration methods and energy sources: frozen, validated configuration objects."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..model import RPM


def _positive(name: str, value, *, allow_none: bool = False, upper: float | None = None):
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value) or value <= 0 or (upper is not None and value > upper):
        rng = f"(0, {upper}]" if upper is not None else "(0, inf)"
        raise ValueError(f"{name} = {value!r} is not allowed; expected a number in {rng}")
    return float(value)


@dataclass(frozen=True)
class HHT:
    """Hilber–Hughes–Taylor α method: implicit, second order, Newton on the full non-linear residual.

    Step rule when `dt` is None: dt = 1 / (points_per_period · f_max), with f_max =
    `max_frequency_hz` if given, else 4 × the top running frequency of the source (its no-load or
    largest prescribed speed), so that 4fu is resolved with `points_per_period` steps per period.
    Newton stops when the remaining correction of every DOF is below newton_tol + newton_rtol ×
    min(|x_i|, βh/γ |v_i|) [m, rad] (estimated from the contraction rate; the relative part is what
    lets the motor angle, ~1e4 rad after a run-up, converge in double precision, and its velocity
    form keeps the motor speed converging relatively too). The iteration matrix is refactored every
    `refactor_every` steps (64) and after a step that needed more than 3 iterations (modified Newton).
    A step may stop after its first correction when a contraction rate measured at an earlier step,
    scaled by the matrix's age and by `rate_safety` (10: the estimated remaining error is then ≤ 1/10
    of the tolerance), says the remaining error is below the tolerance; `rate_safety = inf` always
    iterates at least twice. Until session 5 the defaults were 16 and 100 (and a refactor forgot the
    rate, which was measured again every 9 steps): on ROSS's rotor_example 1.345 iterations per
    step then, 1.001 now, 0.65× the time per step; a 12 s run-up of the paper rotor moves by 2e-8
    of its speed. What the iterations leave stays below the tolerance either way, but its size below
    it depends on these settings: a signal far below newton_tol (a 2e-16 rad twist line against
    1e-13) wants a smaller newton_tol, not luck (tests/test_torsion_lines.py).
    """

    alpha: float = -0.05
    dt: Optional[float] = None
    points_per_period: float = 20.0
    max_frequency_hz: Optional[float] = None
    newton_tol: float = 1e-13
    newton_rtol: float = 1e-12
    max_iterations: int = 10
    jacobian_every_iteration: bool = False
    refactor_every: int = 64
    rate_safety: float = 10.0

    def __post_init__(self):
        if isinstance(self.alpha, bool) or not isinstance(self.alpha, (int, float)) or \
                not (-1.0 / 3.0 <= self.alpha <= 0.0):
            raise ValueError(f"HHT alpha = {self.alpha!r} is not allowed; expected a number in [-1/3, 0]")
        object.__setattr__(self, "dt", _positive("HHT dt", self.dt, allow_none=True, upper=1.0))
        object.__setattr__(self, "points_per_period", _positive("HHT points_per_period", self.points_per_period))
        object.__setattr__(self, "max_frequency_hz", _positive("HHT max_frequency_hz", self.max_frequency_hz,
                                                               allow_none=True, upper=1e7))
        object.__setattr__(self, "newton_tol", _positive("HHT newton_tol", self.newton_tol, upper=1.0))
        if isinstance(self.newton_rtol, bool) or not isinstance(self.newton_rtol, (int, float)) or \
                not 0.0 <= self.newton_rtol <= 1e-3:
            raise ValueError(f"HHT newton_rtol = {self.newton_rtol!r} is not allowed; expected a number in [0, 1e-3]")
        object.__setattr__(self, "newton_rtol", float(self.newton_rtol))
        if isinstance(self.max_iterations, bool) or not isinstance(self.max_iterations, int) or \
                not 1 <= self.max_iterations <= 100:
            raise ValueError(f"HHT max_iterations = {self.max_iterations!r}; expected an integer in [1, 100]")
        if isinstance(self.rate_safety, bool) or not isinstance(self.rate_safety, (int, float)) or \
                not self.rate_safety >= 1.0:
            raise ValueError(f"HHT rate_safety = {self.rate_safety!r} is not allowed; expected a number in [1, inf]")
        object.__setattr__(self, "rate_safety", float(self.rate_safety))
        if isinstance(self.refactor_every, bool) or not isinstance(self.refactor_every, int) or \
                not 1 <= self.refactor_every <= 10000:
            raise ValueError(f"HHT refactor_every = {self.refactor_every!r}; expected an integer in [1, 10000] steps")

    @property
    def beta(self) -> float:
        """Newmark β = (1 − α)² / 4."""
        return 0.25 * (1.0 - self.alpha) ** 2

    @property
    def gamma(self) -> float:
        """Newmark γ = 1/2 − α."""
        return 0.5 - self.alpha


@dataclass(frozen=True)
class RK45:
    """Dormand–Prince 5(4) with error control (explicit); `fixed_dt` turns the control off."""

    rtol: float = 1e-7
    atol: float = 1e-12
    first_step: float = 1e-6
    min_step: float = 1e-12
    fixed_dt: Optional[float] = None

    def __post_init__(self):
        object.__setattr__(self, "rtol", _positive("RK45 rtol", self.rtol, upper=0.1))
        object.__setattr__(self, "atol", _positive("RK45 atol", self.atol, upper=1.0))
        object.__setattr__(self, "first_step", _positive("RK45 first_step", self.first_step, upper=1.0))
        object.__setattr__(self, "min_step", _positive("RK45 min_step", self.min_step, upper=1.0))
        object.__setattr__(self, "fixed_dt", _positive("RK45 fixed_dt", self.fixed_dt, allow_none=True, upper=1.0))


@dataclass(frozen=True)
class RK4:
    """Classical fourth-order Runge–Kutta with a fixed step dt [s] (explicit)."""

    dt: float = 1e-5

    def __post_init__(self):
        object.__setattr__(self, "dt", _positive("RK4 dt", self.dt, upper=1.0))


@dataclass(frozen=True)
class PrescribedSpeed:
    """The ideal source: the motor node's speed follows a piecewise-linear profile speed_rpm(time [s])."""

    time: tuple
    speed_rpm: tuple

    def __post_init__(self):
        t = np.asarray(self.time, dtype=float).ravel()
        s = np.asarray(self.speed_rpm, dtype=float).ravel()
        if t.size < 2 or t.size != s.size:
            raise ValueError(f"PrescribedSpeed needs matching time and speed_rpm lists of at least 2 points; "
                             f"got {t.size} and {s.size}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(s))):
            raise ValueError("PrescribedSpeed time and speed_rpm must be finite")
        if np.any(np.diff(t) <= 0):
            raise ValueError(f"PrescribedSpeed time must be strictly increasing; got {t.tolist()}")
        if np.any(s < 0) or np.any(s > 1e5):
            raise ValueError(f"PrescribedSpeed speed_rpm must lie in [0, 100000]; got {s.tolist()}")
        object.__setattr__(self, "time", tuple(t.tolist()))
        object.__setattr__(self, "speed_rpm", tuple(s.tolist()))

    @classmethod
    def constant(cls, speed_rpm: float, t_end: float = 1e3) -> "PrescribedSpeed":
        """A constant speed [rpm] (up to t_end [s], kept after)."""
        return cls(time=(0.0, float(t_end)), speed_rpm=(float(speed_rpm), float(speed_rpm)))

    @classmethod
    def ramp(cls, acceleration_rpm_per_s: float, t_end: float, initial_speed_rpm: float = 0.0) -> "PrescribedSpeed":
        """A constant angular acceleration [rpm/s] from an initial speed [rpm] up to t_end [s]."""
        return cls(time=(0.0, float(t_end)),
                   speed_rpm=(float(initial_speed_rpm), float(initial_speed_rpm) + acceleration_rpm_per_s * t_end))

    def arrays(self):
        """Knot times [s], speeds [rad/s] and angles [rad] (angle 0 at the first knot)."""
        t = np.asarray(self.time)
        w = np.asarray(self.speed_rpm) * RPM
        angle = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
        return t, w, angle

    @property
    def max_speed(self) -> float:
        """Largest speed of the profile [rad/s]."""
        return max(self.speed_rpm) * RPM


@dataclass(frozen=True)
class FreeSpin:
    """No source: the rotor spins freely from its initial speed (for conservation checks)."""
