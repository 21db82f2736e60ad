"""Modal analysis of the linear rotor model: Campbell diagram, critical speeds, mode shapes, fitting."""

from .campbell import campbell, critical_speed_map, critical_speeds, mode_shapes
from .fit import FitResult, fit_rotor

__all__ = ["FitResult", "campbell", "critical_speed_map", "critical_speeds", "fit_rotor", "mode_shapes"]
