"""Physical sanity checks: warnings (not errors) for models that are legal but suspicious."""

from __future__ import annotations

import math
import warnings

from .model import Rotor, ShaftSegment


class RotorSanityWarning(UserWarning):
    """A rotor model that is valid but probably not what was meant."""


def sanity_warnings(rotor: Rotor) -> list[str]:
    """The list of sanity messages of a rotor (element aspect ratios, mass and stiffness contrasts)."""
    out = []
    where = rotor.source_file or rotor.name
    shaft_mass = 0.0
    shaft_stiffness = []
    for k, seg in enumerate(rotor.segments):
        if not isinstance(seg, ShaftSegment):
            continue
        le = seg.length / seg.elements
        ratio = le / seg.outer_diameter
        if ratio > 10.0:
            out.append(f"{where}: segment[{k}]: elements {ratio:.3g} diameters long (> 10): refine the mesh "
                       f"(elements = {seg.elements}) for bending modes")
        if ratio < 0.02:
            out.append(f"{where}: segment[{k}]: elements only {ratio:.3g} diameters long (< 0.02): "
                       f"ill-conditioned, merge elements")
        shaft_mass += seg.mass
        # lateral stiffness of the segment as a simply supported beam [N/m]
        shaft_stiffness.append(48.0 * seg.material.young_modulus * seg.area_moment / seg.length ** 3)
    for d in rotor.disks:
        if shaft_mass > 0 and d.mass > 1e3 * shaft_mass:
            out.append(f"{where}: disk[{d.index}]: mass {d.mass:.3g} kg is {d.mass / shaft_mass:.3g} times the "
                       f"shaft's ({shaft_mass:.3g} kg): check the units")
    if shaft_stiffness:
        k_shaft = min(shaft_stiffness)
        for b in rotor.bearings:
            kb = max(b.kxx, b.kyy)
            if 0 < kb < 1e-4 * k_shaft:
                out.append(f"{where}: bearing[{b.index}]: kxx = {kb:.3g} N/m is {k_shaft / kb:.3g} times softer "
                           f"than the shaft ({k_shaft:.3g} N/m): check the units")
    return out


def warn_sanity(rotor: Rotor, stacklevel: int = 3) -> None:
    """Emit a RotorSanityWarning for every sanity message of a rotor."""
    for msg in sanity_warnings(rotor):
        warnings.warn(msg, RotorSanityWarning, stacklevel=stacklevel)


def warn_aliasing(save_dt: float, top_speed: float | None, stacklevel: int = 3) -> None:
    """Warn when the save rate's Nyquist frequency is below 4× the top running frequency."""
    if top_speed is None or top_speed <= 0:
        return
    nyquist = 0.5 / save_dt
    f_top = top_speed / (2.0 * math.pi)
    if nyquist < 4.0 * f_top:
        warnings.warn(f"save_dt = {save_dt:g} s gives a Nyquist frequency of {nyquist:.4g} Hz, below 4x the top "
                      f"running frequency ({4 * f_top:.4g} Hz): the 2fu and 4fu lines will alias; use "
                      f"save_dt <= {1.0 / (8.0 * f_top):.3g} s", RotorSanityWarning, stacklevel=stacklevel)


__all__ = ["RotorSanityWarning", "sanity_warnings", "warn_sanity", "warn_aliasing"]
