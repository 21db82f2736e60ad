"""Assembly of the global matrices of a rotor, in LAPACK band storage (and scipy.sparse on request)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from ..model import DOF_PER_NODE, Coupling, Rotor, ShaftSegment
from . import _kernels
from .elements import bearing_node, coupling_element, disk_node, shaft_element


@dataclass(frozen=True, eq=False)
class Assembly:
    """The assembled linear model of a rotor at rest, in physical DOFs (6 per node) [SI].

    Band arrays use LAPACK's layout: ``band[kl + i - j, j] = A[i, j]`` with ``kl = bandwidth``.
    The gyroscopic matrix G is to be multiplied by the spin speed Ω [rad/s].
    """

    n_dof: int
    bandwidth: int
    mass_band: np.ndarray
    stiffness_band: np.ndarray
    damping_band: np.ndarray
    gyroscopic_band: np.ndarray
    element_left: np.ndarray      # (ne,) first global DOF of each element
    element_b_left: np.ndarray    # (ne, 12, 12) trilinear gyroscopic forms (elements.ElementMatrices)
    element_b_right: np.ndarray
    node_polar_inertia: np.ndarray  # (n_nodes,) disk polar inertia with a gyroscopic effect [kg·m²]
    gravity_force: np.ndarray     # (n_dof,) weight as a consistent load fixed in space [N, N·m]
    unbalance_node: np.ndarray
    unbalance_mass: np.ndarray
    unbalance_eccentricity: np.ndarray
    unbalance_phase: np.ndarray
    gravity: float

    def _sparse(self, band: np.ndarray) -> sp.csr_matrix:
        kl = self.bandwidth
        offsets = kl - np.arange(2 * kl + 1)
        return sp.dia_matrix((band, offsets), shape=(self.n_dof, self.n_dof)).tocsr()

    @cached_property
    def M(self) -> sp.csr_matrix:
        """Mass matrix [kg, kg·m²]."""
        return self._sparse(self.mass_band)

    @cached_property
    def K(self) -> sp.csr_matrix:
        """Stiffness matrix [N/m, N·m/rad]."""
        return self._sparse(self.stiffness_band)

    @cached_property
    def C(self) -> sp.csr_matrix:
        """Damping matrix (bearings, couplings, proportional) [N·s/m, N·m·s/rad]."""
        return self._sparse(self.damping_band)

    @cached_property
    def G(self) -> sp.csr_matrix:
        """Gyroscopic matrix, skew-symmetric, per unit spin speed [kg·m²]."""
        return self._sparse(self.gyroscopic_band)


def element_matrices(rotor: Rotor) -> list:
    """The ElementMatrices of every element of the rotor, in mesh order."""
    out = []
    alpha = rotor.damping.mass_proportional
    beta = rotor.damping.stiffness_proportional
    for e in rotor.elements:
        seg = rotor.segments[e.segment]
        if isinstance(seg, ShaftSegment):
            mat = seg.material
            out.append(shaft_element(e.length, seg.outer_diameter, seg.inner_diameter, mat.density,
                                     mat.young_modulus, mat.shear_modulus, seg.shear_coefficient,
                                     alpha, beta))
        elif isinstance(seg, Coupling):
            out.append(coupling_element(seg.torsional_stiffness, seg.lateral_stiffness, seg.tilt_stiffness,
                                        seg.axial_stiffness, seg.torsional_damping, seg.lateral_damping,
                                        seg.tilt_damping, seg.axial_damping, seg.mass, seg.polar_inertia,
                                        seg.diametral_inertia))
    return out


def node_blocks(rotor: Rotor):
    """6×6 blocks of every node: mass, stiffness, damping, and the disks' gyroscopic polar inertia."""
    n = rotor.n_nodes
    m = np.zeros((n, 6, 6))
    k = np.zeros((n, 6, 6))
    c = np.zeros((n, 6, 6))
    polar = np.zeros(n)
    for d in rotor.disks:
        md, _ = disk_node(d.mass, d.polar_inertia, d.diametral_inertia)
        m[d.node] += md
        polar[d.node] += d.polar_inertia
    for u in rotor.unbalances:
        # The point mass moves with the node (u, v, w) and spins at radius e: m_u e² on θz.
        m[u.node, 0, 0] += u.mass
        m[u.node, 1, 1] += u.mass
        m[u.node, 2, 2] += u.mass
        m[u.node, 5, 5] += u.mass * u.eccentricity ** 2
    if rotor.motor is not None:
        # The motor's rotor: polar inertia on θz only (it spins in its own bearings).
        m[rotor.motor.node, 5, 5] += rotor.motor.inertia
    for b in rotor.bearings:
        kb, cb = bearing_node(b.kxx, b.kyy, b.kxy, b.kyx, b.cxx, b.cyy, b.cxy, b.cyx, b.kzz, b.czz,
                              b.krx, b.kry, b.crx, b.cry)
        k[b.node] += kb
        c[b.node] += cb
    return m, k, c, polar


def assemble(rotor: Rotor) -> Assembly:
    """Assemble M, K, C, G of a rotor into band storage with a numba kernel (no dense n×n work)."""
    if not isinstance(rotor, Rotor):
        raise TypeError(f"assemble() takes a rotorlib.Rotor, got {type(rotor).__name__}")
    n = rotor.n_dof
    elems = element_matrices(rotor)
    ne = len(elems)
    kl = 2 * DOF_PER_NODE - 1 if ne else DOF_PER_NODE - 1
    el_off = np.array([DOF_PER_NODE * e.left for e in rotor.elements], dtype=np.int64)
    node_off = DOF_PER_NODE * np.arange(rotor.n_nodes, dtype=np.int64)
    nm, nk, nc, polar = node_blocks(rotor)

    def stack(attr):
        return np.array([getattr(e, attr) for e in elems]).reshape(ne, 12, 12)

    b1, b2 = stack("b_left"), stack("b_right")
    gyro_el = (b1 + b2) - np.transpose(b1 + b2, (0, 2, 1))
    gyro_node = np.zeros((rotor.n_nodes, 6, 6))
    gyro_node[:, 3, 4] = polar
    gyro_node[:, 4, 3] = -polar

    bands = {}
    for name, el, nodal in (("mass", stack("mass"), nm), ("stiffness", stack("stiffness"), nk),
                            ("damping", stack("damping"), nc), ("gyroscopic", gyro_el, gyro_node)):
        ab = np.zeros((2 * kl + 1, n))
        if ne:
            _kernels.scatter_banded(np.ascontiguousarray(el), el_off, ab, kl)
        _kernels.scatter_banded(np.ascontiguousarray(nodal), node_off, ab, kl)
        bands[name] = ab

    # Weight: the consistent load of a rigid translation along −y, W = −g M e_y.
    e_y = np.zeros(n)
    e_y[1::DOF_PER_NODE] = 1.0
    offsets = kl - np.arange(2 * kl + 1)
    mass_sp = sp.dia_matrix((bands["mass"], offsets), shape=(n, n))
    gravity_force = -rotor.gravity * (mass_sp @ e_y)

    ub = rotor.unbalances
    return Assembly(
        n_dof=n, bandwidth=kl,
        mass_band=bands["mass"], stiffness_band=bands["stiffness"], damping_band=bands["damping"],
        gyroscopic_band=bands["gyroscopic"],
        element_left=el_off, element_b_left=b1, element_b_right=b2,
        node_polar_inertia=polar, gravity_force=np.asarray(gravity_force),
        unbalance_node=np.array([u.node for u in ub], dtype=np.int64),
        unbalance_mass=np.array([u.mass for u in ub], dtype=float),
        unbalance_eccentricity=np.array([u.eccentricity for u in ub], dtype=float),
        unbalance_phase=np.array([u.phase for u in ub], dtype=float),
        gravity=rotor.gravity,
    )
