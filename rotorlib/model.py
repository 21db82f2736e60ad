"""The rotor model: frozen dataclasses for materials, shaft segments, couplings, disks, bearings,
unbalances, damping, the motor and the load, and the `Rotor` that holds them.

Everything is SI: m, kg, s, rad, N, N·m. Rotational speeds are rad/s inside; the rotor file
speaks rpm in keys that say so (`no_load_speed_rpm`) and the loader converts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Optional, Union

import numpy as np

from .errors import RotorFileError

DOFS = ("u", "v", "w", "theta_x", "theta_y", "theta_z")
"""The six degrees of freedom of a node, in their order inside the node's block."""

DOF_PER_NODE = len(DOFS)
RPM = 2.0 * math.pi / 60.0  # rad/s per rpm


def _fail(table: str, key: str, value, allowed: str):
    raise RotorFileError(f"value {value!r} is not allowed; expected {allowed}", table=table, key=key)


def _number(table: str, key: str, value, *, lo: float | None = None, hi: float | None = None,
            lo_open: bool = False, integer: bool = False) -> float:
    """Check one numeric value against its allowed range and return it as float (or int)."""
    rng = _range_text(lo, hi, lo_open)
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        _fail(table, key, value, ("an integer" if integer else "a number") + rng)
    if integer:
        if isinstance(value, (float, np.floating)) and not float(value).is_integer():
            _fail(table, key, value, "an integer" + rng)
        value = int(value)
    else:
        value = float(value)
        if not math.isfinite(value):
            _fail(table, key, value, "a finite number" + rng)
    if lo is not None and (value < lo or (lo_open and value == lo)):
        _fail(table, key, value, ("an integer" if integer else "a number") + rng)
    if hi is not None and value > hi:
        _fail(table, key, value, ("an integer" if integer else "a number") + rng)
    return value


def _range_text(lo, hi, lo_open) -> str:
    if lo is None and hi is None:
        return ""
    left = "(" if lo_open else "["
    return f" in {left}{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}]"


# Physical bounds used by the validation: generous, but they catch unit slips (mm for m, rpm for
# rad/s) and nonsense.
_MAX_LENGTH = 100.0          # m
_MAX_DIAMETER = 10.0         # m
_MAX_STIFFNESS = 1e15        # N/m or N·m/rad
_MAX_DAMPING = 1e12          # N·s/m or N·m·s/rad
_MAX_MASS = 1e6              # kg
_MAX_INERTIA = 1e6           # kg·m²
_MAX_SPEED = 1e5 * RPM       # rad/s: 100 000 rpm
_MAX_TORQUE = 1e7            # N·m


@dataclass(frozen=True)
class Material:
    """An isotropic elastic material [SI]."""

    name: str
    density: float
    young_modulus: float
    shear_modulus: float

    def __post_init__(self):
        t = f"materials.{self.name}"
        object.__setattr__(self, "density", _number(t, "density", self.density, lo=0.0, hi=1e5, lo_open=True))
        object.__setattr__(self, "young_modulus",
                           _number(t, "young_modulus", self.young_modulus, lo=0.0, hi=1e13, lo_open=True))
        object.__setattr__(self, "shear_modulus",
                           _number(t, "shear_modulus", self.shear_modulus, lo=0.0, hi=1e16, lo_open=True))
        nu = self.poisson_ratio
        if not (-1.0 < nu < 0.5 + 1e-9):
            _fail(t, "shear_modulus", self.shear_modulus,
                  f"a value giving a Poisson ratio E/(2G) - 1 in (-1, 0.5]; got {nu:.4g}")

    @classmethod
    def from_poisson(cls, name: str, density: float, young_modulus: float, poisson_ratio: float) -> "Material":
        """A material from E and ν: G = E / (2 (1 + ν))."""
        t = f"materials.{name}"
        e = _number(t, "young_modulus", young_modulus, lo=0.0, hi=1e13, lo_open=True)
        nu = _number(t, "poisson_ratio", poisson_ratio, lo=-0.999, hi=0.5)
        return cls(name, density, e, e / (2.0 * (1.0 + nu)))

    @property
    def poisson_ratio(self) -> float:
        """Poisson ratio ν = E / (2G) − 1 [-]."""
        return self.young_modulus / (2.0 * self.shear_modulus) - 1.0


@dataclass(frozen=True)
class ShaftSegment:
    """A uniform (possibly hollow) Timoshenko shaft segment meshed into `elements` elements [m]."""

    length: float
    outer_diameter: float
    material: Material
    inner_diameter: float = 0.0
    elements: int = 1
    index: int = 0  # position in the rotor file's segment list, for messages

    def __post_init__(self):
        t = f"segment[{self.index}]"
        object.__setattr__(self, "length", _number(t, "length", self.length, lo=0.0, hi=_MAX_LENGTH, lo_open=True))
        object.__setattr__(self, "outer_diameter", _number(t, "outer_diameter", self.outer_diameter,
                                                           lo=0.0, hi=_MAX_DIAMETER, lo_open=True))
        object.__setattr__(self, "inner_diameter", _number(t, "inner_diameter", self.inner_diameter,
                                                           lo=0.0, hi=_MAX_DIAMETER))
        if self.inner_diameter >= self.outer_diameter:
            _fail(t, "inner_diameter", self.inner_diameter,
                  f"a number in [0, outer_diameter={self.outer_diameter}) (inner must be smaller than outer)")
        object.__setattr__(self, "elements", _number(t, "elements", self.elements, lo=1, hi=10000, integer=True))
        if not isinstance(self.material, Material):
            _fail(t, "material", self.material, "a Material")

    @property
    def area(self) -> float:
        """Cross-section area [m²]."""
        return math.pi * (self.outer_diameter ** 2 - self.inner_diameter ** 2) / 4.0

    @property
    def area_moment(self) -> float:
        """Diametral area moment of inertia I [m⁴] (the polar one is 2I)."""
        return math.pi * (self.outer_diameter ** 4 - self.inner_diameter ** 4) / 64.0

    @property
    def shear_coefficient(self) -> float:
        """Cowper's shear coefficient of a hollow circular section [-]."""
        # Cowper (1966), J. Appl. Mech. 33, table 1: hollow circle.
        nu = self.material.poisson_ratio
        m2 = (self.inner_diameter / self.outer_diameter) ** 2
        return 6.0 * (1 + nu) * (1 + m2) ** 2 / ((7 + 6 * nu) * (1 + m2) ** 2 + (20 + 12 * nu) * m2)

    @property
    def mass(self) -> float:
        """Mass of the whole segment [kg]."""
        return self.material.density * self.area * self.length


@dataclass(frozen=True)
class Coupling:
    """An elastic coupling (the soft element) between two adjacent nodes: springs and dampers [SI]."""

    length: float
    torsional_stiffness: float
    lateral_stiffness: float
    tilt_stiffness: float
    axial_stiffness: float
    torsional_damping: float = 0.0
    lateral_damping: float = 0.0
    tilt_damping: float = 0.0
    axial_damping: float = 0.0
    mass: float = 0.0
    polar_inertia: float = 0.0
    diametral_inertia: float = 0.0
    index: int = 0

    def __post_init__(self):
        t = f"segment[{self.index}]"
        object.__setattr__(self, "length", _number(t, "length", self.length, lo=0.0, hi=_MAX_LENGTH, lo_open=True))
        for name in ("torsional_stiffness", "lateral_stiffness", "tilt_stiffness", "axial_stiffness"):
            object.__setattr__(self, name, _number(t, name, getattr(self, name), lo=0.0, hi=_MAX_STIFFNESS))
        if self.torsional_stiffness == 0.0:
            _fail(t, "torsional_stiffness", 0.0, f"a number in (0, {_MAX_STIFFNESS}] (the coupling transmits the torque)")
        for name in ("torsional_damping", "lateral_damping", "tilt_damping", "axial_damping"):
            object.__setattr__(self, name, _number(t, name, getattr(self, name), lo=0.0, hi=_MAX_DAMPING))
        object.__setattr__(self, "mass", _number(t, "mass", self.mass, lo=0.0, hi=_MAX_MASS))
        for name in ("polar_inertia", "diametral_inertia"):
            object.__setattr__(self, name, _number(t, name, getattr(self, name), lo=0.0, hi=_MAX_INERTIA))


Segment = Union[ShaftSegment, Coupling]


@dataclass(frozen=True)
class Disk:
    """A rigid disk on a node: mass [kg], polar and diametral inertia [kg·m²]."""

    node: int
    mass: float
    polar_inertia: float
    diametral_inertia: float
    index: int = 0

    def __post_init__(self):
        t = f"disk[{self.index}]"
        object.__setattr__(self, "node", _number(t, "node", self.node, lo=0, integer=True))
        object.__setattr__(self, "mass", _number(t, "mass", self.mass, lo=0.0, hi=_MAX_MASS, lo_open=True))
        for name in ("polar_inertia", "diametral_inertia"):
            object.__setattr__(self, name, _number(t, name, getattr(self, name), lo=0.0, hi=_MAX_INERTIA))

    @classmethod
    def from_geometry(cls, node: int, outer_diameter: float, width: float, material: Material,
                      inner_diameter: float = 0.0, index: int = 0) -> "Disk":
        """A disk from its geometry: a hollow cylinder of the material [m]."""
        t = f"disk[{index}]"
        do = _number(t, "outer_diameter", outer_diameter, lo=0.0, hi=_MAX_DIAMETER, lo_open=True)
        di = _number(t, "inner_diameter", inner_diameter, lo=0.0, hi=_MAX_DIAMETER)
        if di >= do:
            _fail(t, "inner_diameter", di, f"a number in [0, outer_diameter={do})")
        w = _number(t, "width", width, lo=0.0, hi=_MAX_LENGTH, lo_open=True)
        ro, ri = do / 2.0, di / 2.0
        mass = material.density * math.pi * (ro ** 2 - ri ** 2) * w
        polar = 0.5 * mass * (ro ** 2 + ri ** 2)
        diametral = 0.25 * mass * (ro ** 2 + ri ** 2) + mass * w ** 2 / 12.0
        return cls(node, mass, polar, diametral, index=index)


@dataclass(frozen=True)
class Bearing:
    """A linear bearing from a node to ground: stiffness [N/m, N·m/rad] and damping [N·s/m, N·m·s/rad]."""

    node: int
    kxx: float
    kyy: Optional[float] = None
    kxy: float = 0.0
    kyx: float = 0.0
    cxx: float = 0.0
    cyy: Optional[float] = None
    cxy: float = 0.0
    cyx: float = 0.0
    kzz: float = 0.0
    czz: float = 0.0
    krx: float = 0.0
    kry: float = 0.0
    crx: float = 0.0
    cry: float = 0.0
    index: int = 0

    def __post_init__(self):
        t = f"bearing[{self.index}]"
        object.__setattr__(self, "node", _number(t, "node", self.node, lo=0, integer=True))
        if self.kyy is None:
            object.__setattr__(self, "kyy", self.kxx)
        if self.cyy is None:
            object.__setattr__(self, "cyy", self.cxx)
        for name in ("kxx", "kyy", "kzz", "krx", "kry"):
            object.__setattr__(self, name, _number(t, name, getattr(self, name), lo=0.0, hi=_MAX_STIFFNESS))
        for name in ("kxy", "kyx"):
            object.__setattr__(self, name, _number(t, name, getattr(self, name), lo=-_MAX_STIFFNESS,
                                                   hi=_MAX_STIFFNESS))
        for name in ("cxx", "cyy", "czz", "crx", "cry"):
            object.__setattr__(self, name, _number(t, name, getattr(self, name), lo=0.0, hi=_MAX_DAMPING))
        for name in ("cxy", "cyx"):
            object.__setattr__(self, name, _number(t, name, getattr(self, name), lo=-_MAX_DAMPING, hi=_MAX_DAMPING))


@dataclass(frozen=True)
class Unbalance:
    """A point mass [kg] at an eccentricity [m] and phase [rad] on a node."""

    node: int
    mass: float
    eccentricity: float
    phase: float = 0.0
    index: int = 0

    def __post_init__(self):
        t = f"unbalance[{self.index}]"
        object.__setattr__(self, "node", _number(t, "node", self.node, lo=0, integer=True))
        object.__setattr__(self, "mass", _number(t, "mass", self.mass, lo=0.0, hi=_MAX_MASS))
        object.__setattr__(self, "eccentricity", _number(t, "eccentricity", self.eccentricity, lo=0.0, hi=_MAX_DIAMETER))
        object.__setattr__(self, "phase", _number(t, "phase_deg", self.phase, lo=-100.0, hi=100.0))

    @property
    def moment(self) -> float:
        """Static unbalance m·e [kg·m]."""
        return self.mass * self.eccentricity


@dataclass(frozen=True)
class Damping:
    """Proportional damping of the shaft elements: C = α M + β K (α [1/s], β [s])."""

    mass_proportional: float = 0.0
    stiffness_proportional: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "mass_proportional",
                           _number("damping", "mass_proportional", self.mass_proportional, lo=0.0, hi=1e4))
        object.__setattr__(self, "stiffness_proportional",
                           _number("damping", "stiffness_proportional", self.stiffness_proportional, lo=0.0, hi=1.0))


MOTOR_CHARACTERISTICS = ("linear", "ramp", "table")


@dataclass(frozen=True)
class Motor:
    """The energy source on θz of a node: torque [N·m] from a characteristic of speed [rad/s] or time [s]."""

    node: int
    characteristic: str = "linear"
    inertia: float = 0.0
    stall_torque: float = 0.0
    no_load_speed: float = 0.0
    initial_torque: float = 0.0
    torque_rate: float = 0.0
    table_speed: tuple = ()
    table_torque: tuple = ()

    def __post_init__(self):
        t = "motor"
        object.__setattr__(self, "node", _number(t, "node", self.node, lo=0, integer=True))
        if self.characteristic not in MOTOR_CHARACTERISTICS:
            _fail(t, "characteristic", self.characteristic, f"one of {', '.join(MOTOR_CHARACTERISTICS)}")
        object.__setattr__(self, "inertia", _number(t, "inertia", self.inertia, lo=0.0, hi=_MAX_INERTIA))
        if self.characteristic == "linear":
            object.__setattr__(self, "stall_torque", _number(t, "stall_torque", self.stall_torque,
                                                             lo=0.0, hi=_MAX_TORQUE, lo_open=True))
            # The file gives rpm: the bound is stated in rpm too.
            rpm = _number(t, "no_load_speed_rpm", self.no_load_speed / RPM, lo=0.0, hi=_MAX_SPEED / RPM,
                          lo_open=True)
            object.__setattr__(self, "no_load_speed", rpm * RPM)
        elif self.characteristic == "ramp":
            object.__setattr__(self, "initial_torque", _number(t, "initial_torque", self.initial_torque,
                                                               lo=-_MAX_TORQUE, hi=_MAX_TORQUE))
            object.__setattr__(self, "torque_rate", _number(t, "torque_rate", self.torque_rate,
                                                            lo=-_MAX_TORQUE, hi=_MAX_TORQUE))
        else:
            speed = tuple(self.table_speed)
            torque = tuple(self.table_torque)
            if len(speed) < 2:
                _fail(t, "speed_rpm", list(speed), "a list of at least 2 speeds")
            if len(torque) != len(speed):
                _fail(t, "torque_nm", list(torque), f"a list of {len(speed)} torques, one per entry of speed_rpm")
            speed = tuple(_number(t, "speed_rpm", s / RPM, lo=0.0, hi=_MAX_SPEED / RPM) * RPM for s in speed)
            torque = tuple(_number(t, "torque_nm", q, lo=-_MAX_TORQUE, hi=_MAX_TORQUE) for q in torque)
            if any(b <= a for a, b in zip(speed, speed[1:])):
                _fail(t, "speed_rpm", [s / RPM for s in speed], "strictly increasing speeds")
            object.__setattr__(self, "table_speed", speed)
            object.__setattr__(self, "table_torque", torque)

    @classmethod
    def linear(cls, node: int, stall_torque: float, no_load_speed_rpm: float, inertia: float = 0.0) -> "Motor":
        """Kononenko's linear motor T(Ω) = stall_torque (1 − Ω / Ω0), Ω0 given in rpm at this edge."""
        rpm = _number("motor", "no_load_speed_rpm", no_load_speed_rpm, lo=0.0, hi=_MAX_SPEED / RPM, lo_open=True)
        return cls(node=node, characteristic="linear", inertia=inertia, stall_torque=stall_torque,
                   no_load_speed=rpm * RPM)

    def torque(self, time: float, speed: float) -> float:
        """Driving torque [N·m] at a time [s] and speed [rad/s]."""
        if self.characteristic == "linear":
            # Kononenko's linear characteristic.
            return self.stall_torque * (1.0 - speed / self.no_load_speed)
        if self.characteristic == "ramp":
            return self.initial_torque + self.torque_rate * time
        return float(np.interp(speed, self.table_speed, self.table_torque))


@dataclass(frozen=True)
class Load:
    """A torque resisting the rotation on a node: viscous [N·m·s/rad] and quadratic [N·m·s²/rad²]."""

    viscous: float = 0.0
    quadratic: float = 0.0
    node: Optional[int] = None

    def __post_init__(self):
        object.__setattr__(self, "viscous", _number("load", "viscous", self.viscous, lo=0.0, hi=_MAX_DAMPING))
        object.__setattr__(self, "quadratic", _number("load", "quadratic", self.quadratic, lo=0.0, hi=_MAX_DAMPING))
        if self.node is not None:
            object.__setattr__(self, "node", _number("load", "node", self.node, lo=0, integer=True))

    def torque(self, speed: float) -> float:
        """Resisting torque [N·m] at a speed [rad/s] (opposes the rotation)."""
        return self.viscous * speed + self.quadratic * speed * abs(speed)


@dataclass(frozen=True)
class Element:
    """One finite element of the mesh: its kind, nodes and length [m]."""

    kind: str            # "shaft" or "coupling"
    left: int
    right: int
    length: float
    segment: int         # index of the segment it belongs to


@dataclass(frozen=True)
class Rotor:
    """A rotor: the line of nodes built from segments, with disks, bearings, unbalances and a source."""

    name: str = "rotor"
    description: str = ""
    segments: tuple = ()
    disks: tuple = ()
    bearings: tuple = ()
    unbalances: tuple = ()
    damping: Damping = field(default_factory=Damping)
    motor: Optional[Motor] = None
    load: Optional[Load] = None
    gravity: float = 0.0
    materials: tuple = ()
    source_file: Optional[str] = None
    source_sha256: Optional[str] = None

    def __post_init__(self):
        for name in ("segments", "disks", "bearings", "unbalances", "materials"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        object.__setattr__(self, "gravity", _number("(top level)", "gravity", self.gravity, lo=0.0, hi=1000.0))
        for i, seg in enumerate(self.segments):
            if not isinstance(seg, (ShaftSegment, Coupling)):
                _fail(f"segment[{i}]", "kind", type(seg).__name__, "a ShaftSegment or a Coupling")
        n = self.n_nodes
        for table, items in (("disk", self.disks), ("bearing", self.bearings), ("unbalance", self.unbalances)):
            for i, item in enumerate(items):
                if item.node >= n:
                    _fail(f"{table}[{i}]", "node", item.node, f"a node index in [0, {n - 1}] (the rotor has {n} nodes)")
        if self.motor is not None and self.motor.node >= n:
            _fail("motor", "node", self.motor.node, f"a node index in [0, {n - 1}] (the rotor has {n} nodes)")
        if self.load is not None and self.load.node is not None and self.load.node >= n:
            _fail("load", "node", self.load.node, f"a node index in [0, {n - 1}] (the rotor has {n} nodes)")
        if not self.segments and not self.disks:
            _fail("disk", "node", None, "at least one disk on a rotor without shaft segments (a single-node rotor)")

    # -- mesh -----------------------------------------------------------------------------------
    @property
    def elements(self) -> tuple:
        """The finite elements, in order along z."""
        out = []
        node = 0
        for k, seg in enumerate(self.segments):
            if isinstance(seg, ShaftSegment):
                le = seg.length / seg.elements
                for _ in range(seg.elements):
                    out.append(Element("shaft", node, node + 1, le, k))
                    node += 1
            else:
                out.append(Element("coupling", node, node + 1, seg.length, k))
                node += 1
        return tuple(out)

    @property
    def n_elements(self) -> int:
        """Number of finite elements."""
        return sum(s.elements if isinstance(s, ShaftSegment) else 1 for s in self.segments)

    @property
    def n_nodes(self) -> int:
        """Number of nodes (1 for a rotor without segments)."""
        return self.n_elements + 1

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom, 6 per node."""
        return DOF_PER_NODE * self.n_nodes

    @property
    def node_z(self) -> np.ndarray:
        """Axial position of every node [m]."""
        z = [0.0]
        for e in self.elements:
            z.append(z[-1] + e.length)
        return np.asarray(z)

    @property
    def motor_node(self) -> int:
        """Node the source drives (the motor's, else 0)."""
        return self.motor.node if self.motor is not None else 0

    def dof_index(self, node: int, dof: str) -> int:
        """Global index of a node's DOF (`dof` one of rl.DOFS)."""
        if dof not in DOFS:
            raise ValueError(f"dof {dof!r} is not one of {DOFS}")
        if isinstance(node, bool) or not isinstance(node, (int, np.integer)) or not 0 <= node < self.n_nodes:
            raise ValueError(f"node {node!r} is not a node index in [0, {self.n_nodes - 1}]")
        return DOF_PER_NODE * int(node) + DOFS.index(dof)

    def element_index(self, kind: str) -> tuple:
        """Indices of the elements of a kind ("shaft" or "coupling")."""
        return tuple(i for i, e in enumerate(self.elements) if e.kind == kind)

    @property
    def mass(self) -> float:
        """Total mass: shaft, couplings, disks, unbalances [kg]."""
        m = sum(s.mass for s in self.segments)
        return m + sum(d.mass for d in self.disks) + sum(u.mass for u in self.unbalances)

    def replace(self, **changes) -> "Rotor":
        """A copy with some fields changed (validated again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return Rotor(**values)
