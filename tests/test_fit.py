"""fit_rotor: recovering known parameters from modal targets; parameter paths."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

import rotorlib as rl
from rotorlib.modal import fit_rotor
from rotorlib.modal.fit import evaluate_targets, get_parameter, set_parameter

RPM = 2 * math.pi / 60
STEEL = rl.Material("steel", 7810.0, 211e9, 81.2e9)


def jeffcott(k=1e6, m=10.0, Ip=0.2, Id=0.1, kr=2e4):
    return rl.Rotor(name="jeffcott", disks=(rl.Disk(0, m, Ip, Id),),
                    bearings=(rl.Bearing(0, k, krx=kr, kry=kr, kzz=1e6),))


@pytest.mark.parametrize("method", ["tracked", "undamped"])
def test_recovers_jeffcott_stiffness(method):
    m, k_true = 10.0, 3.7e6
    target = math.sqrt(k_true / m) / RPM               # closed-form 1X critical speed [rpm]
    res = fit_rotor(jeffcott(1e6, m), ["bearing[0].kxx"],
                    [{"critical_speed_rpm": target, "harmonic": 1, "whirl": "forward", "order": 1}],
                    bounds={"bearing[0].kxx": (1e5, 1e8)}, n_modes=4, n_speeds=21, critical_method=method)
    assert res.success
    assert res.values["bearing[0].kxx"] == pytest.approx(k_true, rel=1e-4)
    b = res.rotor.bearings[0]
    assert b.kxx == pytest.approx(k_true, rel=1e-4) and b.kyy == b.kxx       # kyy followed kxx
    assert abs(res.relative_error[0]) < 1e-6
    assert res.initial["bearing[0].kxx"] == 1e6


def test_recovers_two_parameters_from_a_critical_speed_and_a_frequency():
    """Translation stiffness from the 1X critical speed, tilt stiffness from the forward tilt
    frequency at 10 000 rpm (closed form of Id ω² − Ip Ω ω − kr = 0)."""
    m, Ip, Id, k_true, kr_true = 10.0, 0.2, 0.1, 3.7e6, 3e4
    W = 10000 * RPM
    f_tilt = (Ip * W + math.sqrt((Ip * W) ** 2 + 4 * Id * kr_true)) / (2 * Id) / (2 * math.pi)
    targets = [{"critical_speed_rpm": math.sqrt(k_true / m) / RPM, "whirl": "forward", "order": 1},
               {"frequency_hz": f_tilt, "speed_rpm": 10000.0, "whirl": "forward", "order": 2}]
    rotor = jeffcott(1e6, m, Ip, Id, kr=1e4)
    res = fit_rotor(rotor, {"bearing[0].kxx": 2e6, "bearing[0].krx": 1e4}, targets,
                    ties={"bearing[0].kry": ("bearing[0].krx", 1.0)}, n_modes=4, critical_method="undamped")
    assert res.values["bearing[0].kxx"] == pytest.approx(k_true, rel=1e-4)
    assert res.values["bearing[0].krx"] == pytest.approx(kr_true, rel=1e-4)
    assert res.rotor.bearings[0].kry == pytest.approx(kr_true, rel=1e-4)
    ds = res.dataset()
    assert isinstance(ds, xr.Dataset) and list(ds.parameter.values) == ["bearing[0].kxx", "bearing[0].krx"]
    for v in ds.attrs.values():
        assert isinstance(v, (str, int, float))
    assert "bearing[0].kxx" in res.summary()


def test_missing_target_counts_as_error():
    ach, _ = evaluate_targets(jeffcott(3.7e6), [{"critical_speed_rpm": 1000.0, "order": 5}], n_modes=4)
    assert np.isnan(ach[0])


# ------------------------------------------------------------------------- parameter paths
def two_bearing_rotor():
    segs = (rl.ShaftSegment(0.5, 0.05, STEEL, elements=2, index=0),
            rl.Coupling(0.05, 1e3, 1e5, 1e2, 1e7, index=1),
            rl.ShaftSegment(0.3, 0.04, STEEL, elements=2, index=2))
    return rl.Rotor(segments=segs, materials=(STEEL,), disks=(rl.Disk(2, 5.0, 0.05, 0.03),),
                    bearings=(rl.Bearing(0, 1e7, kzz=1e8), rl.Bearing(2, 2e7, kyy=3e7)))


def test_set_and_get_parameters():
    r = two_bearing_rotor()
    r1 = set_parameter(r, "bearing[1].kxx", 5e7)
    assert r1.bearings[1].kxx == 5e7 and r1.bearings[1].kyy == 3e7          # kyy differed: kept
    r2 = set_parameter(r, "bearing[*].cxx", 100.0)
    assert all(b.cxx == 100.0 and b.cyy == 100.0 for b in r2.bearings)
    r3 = set_parameter(r, "segment[2].outer_diameter", 0.045)
    assert r3.segments[2].outer_diameter == 0.045 and r3.segments[0].outer_diameter == 0.05
    r4 = set_parameter(r, "segment[1].torsional_stiffness", 2e3)
    assert r4.segments[1].torsional_stiffness == 2e3
    r5 = set_parameter(r, "material[steel].young_modulus", 200e9)
    assert r5.segments[0].material.young_modulus == 200e9 and r5.segments[2].material.young_modulus == 200e9
    assert r5.materials[0].young_modulus == 200e9
    r6 = set_parameter(r, "damping.stiffness_proportional", 1e-5)
    assert r6.damping.stiffness_proportional == 1e-5
    assert get_parameter(r, "disk[0].polar_inertia") == 0.05
    assert get_parameter(set_parameter(r, "gravity", 9.81), "gravity") == 9.81


@pytest.mark.parametrize("path", ["bearing.kxx", "bearing[5].kxx", "bearing[0].nope", "foo[0].kxx", "disk[0]",
                                  "damping[0].stiffness_proportional", "material[iron].density", "bearing[x].kxx",
                                  3])
def test_bad_parameter_paths(path):
    with pytest.raises(ValueError):
        get_parameter(two_bearing_rotor(), path)


def test_bad_fit_arguments():
    r = jeffcott()
    good = [{"critical_speed_rpm": 5000.0}]
    with pytest.raises(ValueError):
        fit_rotor(r, [], good)
    with pytest.raises(ValueError):
        fit_rotor(r, ["bearing[0].kxx"], [])
    with pytest.raises(ValueError):
        fit_rotor(r, ["bearing[0].kxx"], [{"frequency_hz": 10.0}])              # no speed_rpm
    with pytest.raises(ValueError):
        fit_rotor(r, ["bearing[0].kxx"], [{"critical_speed_rpm": 5000.0, "colour": "red"}])
    with pytest.raises(ValueError):
        fit_rotor(r, ["bearing[0].kxx"], good, bounds={"bearing[0].kyy": (1, 2)})
    with pytest.raises(ValueError):
        fit_rotor(r, ["bearing[0].kxx"], good, ties={"bearing[0].kyy": ("disk[0].mass", 1.0)})
    with pytest.raises(ValueError):
        fit_rotor(r, ["bearing[0].kxy"], good)                                   # starts at 0: no log
    with pytest.raises(TypeError):
        fit_rotor("rotor.toml", ["bearing[0].kxx"], good)
