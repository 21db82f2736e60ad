"""Hypothesis property tests: random valid rotors assemble into matrices with the structure physics
demands; random invalid ones (one field broken) always raise RotorFileError."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rotorlib as rl

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
U, V, W, TX, TY, TZ = range(6)

pos = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False)  # noqa: E731


@st.composite
def rotor_dicts(draw):
    """A valid rotor file content: 1–4 shaft segments, an optional coupling, 0–2 disks, 1–3 bearings."""
    mat = {"density": draw(pos(1000.0, 20000.0)), "young_modulus": draw(pos(1e10, 5e11))}
    nu = draw(pos(0.0, 0.49))
    if draw(st.booleans()):
        mat["poisson_ratio"] = nu
    else:
        mat["shear_modulus"] = mat["young_modulus"] / (2 * (1 + nu))
    segments = []
    for _ in range(draw(st.integers(1, 4))):
        do = draw(pos(0.01, 0.2))
        seg = {"length": draw(pos(0.05, 2.0)), "outer_diameter": do, "material": "m",
               "elements": draw(st.integers(1, 4))}
        hollow = draw(st.sampled_from([0.0, 0.0, 0.3, 0.9]))
        if hollow:
            seg["inner_diameter"] = hollow * do
        segments.append(seg)
    if draw(st.booleans()):
        coupling = {"kind": "coupling", "length": draw(pos(0.01, 0.2)),
                    "torsional_stiffness": draw(pos(1e2, 1e7)), "lateral_stiffness": draw(pos(1e4, 1e9)),
                    "tilt_stiffness": draw(pos(1e2, 1e7)), "axial_stiffness": draw(pos(1e4, 1e9)),
                    "torsional_damping": draw(pos(0.0, 10.0)), "mass": draw(pos(0.1, 5.0)),
                    "polar_inertia": draw(pos(1e-4, 0.1)), "diametral_inertia": draw(pos(1e-4, 0.1))}
        segments.insert(draw(st.integers(0, len(segments))), coupling)
    n_nodes = 1 + sum(s.get("elements", 1) for s in segments)
    node = st.integers(0, n_nodes - 1)
    disks = []
    for _ in range(draw(st.integers(0, 2))):
        if draw(st.booleans()):
            disks.append({"node": draw(node), "mass": draw(pos(0.1, 100.0)), "polar_inertia": draw(pos(0.0, 1.0)),
                          "diametral_inertia": draw(pos(0.0, 1.0))})
        else:
            do = draw(pos(0.05, 0.5))
            disks.append({"node": draw(node), "outer_diameter": do, "inner_diameter": 0.2 * do,
                          "width": draw(pos(0.005, 0.1)), "material": "m"})
    bearings = []
    for _ in range(draw(st.integers(1, 3))):
        kxx = draw(pos(1e4, 1e9))
        kyy = draw(pos(1e4, 1e9))
        k = min(kxx, kyy)
        b = {"node": draw(node), "kxx": kxx, "kyy": kyy,
             "kxy": draw(pos(-0.4, 0.4)) * k, "kyx": draw(pos(-0.4, 0.4)) * k,
             "cxx": draw(pos(0.0, 1e3)), "kzz": draw(st.sampled_from([0.0, 1e7]))}
        bearings.append(b)
    data = {"name": "random", "gravity": draw(st.sampled_from([0.0, 9.81])), "materials": {"m": mat},
            "segment": segments, "bearing": bearings}
    if disks:
        data["disk"] = disks
    if draw(st.booleans()):
        data["unbalance"] = [{"node": draw(node), "mass": draw(pos(0.0, 0.01)), "eccentricity": draw(pos(0.0, 0.1)),
                              "phase_deg": draw(pos(-180.0, 180.0))}]
    if draw(st.booleans()):
        data["damping"] = {"mass_proportional": draw(pos(0.0, 1.0)), "stiffness_proportional": draw(pos(0.0, 1e-4))}
    if draw(st.booleans()):
        data["motor"] = {"node": draw(node), "inertia": draw(pos(0.0, 0.1)), "stall_torque": draw(pos(0.1, 100.0)),
                         "no_load_speed_rpm": draw(pos(100.0, 60000.0))}
    return data


def bearing_antisymmetric_part(rotor):
    n = rotor.n_dof
    a = np.zeros((n, n))
    for b in rotor.bearings:
        o = 6 * b.node
        a[o + U, o + V] += (b.kxy - b.kyx) / 2
        a[o + V, o + U] -= (b.kxy - b.kyx) / 2
    return a


@SETTINGS
@given(rotor_dicts())
def test_random_valid_rotors_have_sound_matrices(data):
    rotor = rl.rotor_from_dict(data)
    a = rl.assemble(rotor)
    M, K, C, G = (getattr(a, x).toarray() for x in "MKCG")
    n = rotor.n_dof
    assert M.shape == K.shape == C.shape == G.shape == (n, n)
    # M: symmetric positive definite.
    np.testing.assert_array_equal(M, M.T)
    sla.cholesky(M, lower=True)
    # K: symmetric except for the bearings' cross-coupling, whose antisymmetric part is exactly (kxy − kyx)/2;
    # its symmetric part is positive semi-definite.
    anti = 0.5 * (K - K.T)
    np.testing.assert_allclose(anti, bearing_antisymmetric_part(rotor), rtol=0, atol=1e-9 * np.abs(K).max())
    sym = 0.5 * (K + K.T)
    lam = np.linalg.eigvalsh(sym)
    assert lam.min() >= -1e-9 * lam.max()
    # The spin is free: K θz-rigid = 0 (no torsional ground spring).
    spin = np.zeros(n)
    spin[TZ::6] = 1.0
    assert np.abs(K @ spin).max() <= 1e-9 * np.abs(K).max()
    # G skew-symmetric, C's symmetric part PSD.
    np.testing.assert_array_equal(G, -G.T)
    csym = 0.5 * (C + C.T)
    if np.abs(csym).max() > 0:
        assert np.linalg.eigvalsh(csym).min() >= -1e-9 * np.abs(csym).max()
    # Gravity: −g M e_y, its v components sum to −g × total mass.
    e_y = np.zeros(n)
    e_y[V::6] = 1.0
    np.testing.assert_allclose(a.gravity_force, -rotor.gravity * (M @ e_y), rtol=1e-12, atol=1e-9)
    assert a.gravity_force[V::6].sum() == pytest.approx(-rotor.gravity * rotor.mass, rel=1e-10, abs=1e-12)
    # Total translational mass = rotor mass, whatever the mesh.
    e_x = np.zeros(n)
    e_x[U::6] = 1.0
    assert e_x @ M @ e_x == pytest.approx(rotor.mass, rel=1e-10)
    assert e_y @ M @ e_y == pytest.approx(rotor.mass, rel=1e-10)


# ---------------------------------------------------------------- one field made invalid
BAD_NUMBERS = st.sampled_from([math.nan, math.inf, -math.inf, "1.0", True, [1.0]])


def _bad_positive():
    return st.one_of(BAD_NUMBERS, st.floats(-1e6, 0.0, allow_nan=False))


def _corruptions(data):
    """(path, strategy of bad values) for fields of this rotor."""
    out = [(("gravity",), st.one_of(BAD_NUMBERS, st.floats(-1e3, -1e-6), st.floats(1001.0, 1e6))),
           (("materials", "m", "density"), _bad_positive()),
           (("materials", "m", "young_modulus"), st.one_of(st.sampled_from([math.nan, math.inf, True]),
                                                            st.floats(-1e12, 0.0, allow_nan=False))),
           (("unknown_key",), st.just(1.0))]
    for i, seg in enumerate(data["segment"]):
        out.append((("segment", i, "length"), _bad_positive()))
        out.append((("segment", i, "extra_key"), st.just(0.0)))
        if seg.get("kind", "shaft") == "shaft":
            out.append((("segment", i, "outer_diameter"), _bad_positive()))
            out.append((("segment", i, "elements"), st.one_of(st.integers(-5, 0), st.just(2.5), BAD_NUMBERS)))
            out.append((("segment", i, "inner_diameter"), st.floats(1.0, 5.0).map(lambda q, d=seg: q * d[
                "outer_diameter"])))
            out.append((("segment", i, "material"), st.sampled_from(["nope", 3, True])))
        else:
            out.append((("segment", i, "torsional_stiffness"), _bad_positive()))
            out.append((("segment", i, "lateral_stiffness"), st.one_of(BAD_NUMBERS, st.floats(-1e6, -1e-3))))
    n_nodes = 1 + sum(s.get("elements", 1) for s in data["segment"])
    for i, _ in enumerate(data["bearing"]):
        out.append((("bearing", i, "node"), st.one_of(st.integers(n_nodes, n_nodes + 10), st.integers(-5, -1),
                                                     st.just(0.5), BAD_NUMBERS)))
        out.append((("bearing", i, "kxx"), st.one_of(BAD_NUMBERS, st.floats(-1e9, -1e-3))))
        out.append((("bearing", i, "cxx"), st.one_of(BAD_NUMBERS, st.floats(-1e3, -1e-3))))
    for i, _ in enumerate(data.get("disk", [])):
        out.append((("disk", i, "node"), st.integers(n_nodes, n_nodes + 10)))
    if "motor" in data:
        out.append((("motor", "no_load_speed_rpm"), st.one_of(BAD_NUMBERS, st.floats(1.001e5, 1e9),
                                                               st.floats(-1e5, 0.0))))
        out.append((("motor", "characteristic"), st.sampled_from(["ramp", "table", "steam", 1])))
        out.append((("motor", "node"), st.integers(n_nodes, n_nodes + 10)))
    return out


@SETTINGS
@given(st.data())
def test_random_invalid_rotors_raise_rotorfile_error(data):
    valid = data.draw(rotor_dicts())
    options = _corruptions(valid)
    path, values = data.draw(st.sampled_from(options))
    bad = data.draw(values)
    broken = copy.deepcopy(valid)
    target = broken
    for p in path[:-1]:
        target = target[p]
    target[path[-1]] = bad
    with pytest.raises(rl.RotorFileError) as info:
        rl.rotor_from_dict(broken, source="random.toml")
    assert type(info.value) is rl.RotorFileError
    msg = str(info.value)
    assert "random.toml" in msg
    key = path[-1]
    if key == "characteristic" and bad in ("ramp", "table"):
        key = {"ramp": "initial_torque", "table": "torque_nm"}[bad]   # the now missing required key
    assert f"'{key}'" in msg or key in msg, msg
