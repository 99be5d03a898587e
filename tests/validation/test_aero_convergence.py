"""Discretisation convergence of ipmc.physics.wing.performance (model.md sec. 2, "show
convergence").

Phases. In attached flow every signal of the no-torsion wing is a smooth periodic function of
the phase, and the mean over N equally spaced phases (end point excluded) of such a function
converges exponentially (it is exact for trigonometric polynomials of degree < N): 180 and 1440
phases agree to rounding. Where the dynamic-stall switch cuts in during the cycle the loads jump,
and the phase mean converges only like 1/N, erratically (measured for Anax, 6.5 deg, 3 m/s, 3 V,
against 11520 phases: lift error 3.3e-3, 4.8e-3, 7.4e-4, 1.3e-3, 2.6e-4 at 180 ... 2880 phases).

Strips. The strips sit at the Gauss-Legendre nodes of the free length (ipmc.physics.wing docstring),
so the span integral of the smooth elastic loads converges exponentially: measured for Anax at
6.5 deg, 3 m/s, 1 V, lift, thrust and power at 10, 20, 40 and 160 strips agree to ~1e-14 (a
midpoint rule, the earlier choice, left the power 1.2e-3 off at 20 strips and converged as
N^-2). The required criterion, 20 vs 160 strips within 1e-3, is therefore met with a wide margin;
the test below also checks the much stronger 1e-8, the level that distinguishes a Gauss rule
from any low-order rule (a midpoint rule would need ~10^4 strips for it).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.wing import performance
from ipmc.seed import SPECIES

NAMES = ("aeshna_multicolor", "anax_parthenope_julius", "sympetrum_frequens")
MATERIAL = IPMC()
WINGS = Wing(
    length=np.array([SPECIES[n].length for n in NAMES])[:, None],
    width=np.array([SPECIES[n].width for n in NAMES])[:, None],
    thickness=0.3e-3,
)
# attached over the whole cycle for all three species (checked below): pitch, speed pairs
PITCH = np.radians([2.0, 6.5, 6.5])
SPEED = np.array([3.0, 6.0, 8.0])


def _rel(a, b):
    return np.abs(a / b - 1.0)


@pytest.mark.parametrize("method", ["section75", "strip"])
def test_phase_convergence_away_from_stall(method):
    coarse = performance(WINGS, MATERIAL, pitch=PITCH, speed=SPEED, method=method)
    fine = performance(WINGS, MATERIAL, pitch=PITCH, speed=SPEED, method=method, n_phase=1440)
    assert np.allclose(coarse.attached_fraction, 1.0, rtol=0, atol=1e-12)  # sum of weights
    for field in ("lift", "thrust", "power"):
        # exponential convergence: rounding level (the required bound is 1e-3)
        assert np.max(_rel(getattr(coarse, field), getattr(fine, field))) < 1e-10, field


def test_phase_convergence_with_stall_is_first_order():
    # Sympetrum at 6.5 deg stalls over part of the cycle (model.md's stall switch): in
    # vacuo at 3 m/s and 1 V, in air (the coupled motion, smaller) at 1.5 m/s and 5 V; the mean
    # is then only first-order accurate in 1/N: 180 phases are within a few 1e-3.
    kwargs = dict(pitch=math.radians(6.5), speed=1.5, voltage=5.0)
    coarse = performance(SPECIES["sympetrum_frequens"], MATERIAL, **kwargs)
    fine = performance(SPECIES["sympetrum_frequens"], MATERIAL, n_phase=1440, **kwargs)
    assert 0.0 < float(coarse.attached_fraction) < 1.0
    assert _rel(float(coarse.lift), float(fine.lift)) < 2e-2


def test_strip_convergence():
    coarse = performance(WINGS, MATERIAL, pitch=PITCH, speed=SPEED, method="strip")
    fine = performance(WINGS, MATERIAL, pitch=PITCH, speed=SPEED, method="strip", n_strips=160)
    # attached everywhere (a weighted sum of ones: 1 to rounding)
    assert np.allclose(fine.attached_fraction, 1.0, rtol=0, atol=1e-12)
    assert np.max(_rel(coarse.lift, fine.lift)) < 1e-3
    assert np.max(_rel(coarse.thrust, fine.thrust)) < 1e-3
    assert np.max(_rel(coarse.power, fine.power)) < 1e-3


def test_strip_rule_converges_exponentially():
    # 1e-8 after 20 Gauss strips (module docstring): a low-order rule cannot get there.
    coarse = performance(WINGS, MATERIAL, pitch=PITCH, speed=SPEED, method="strip")
    fine = performance(WINGS, MATERIAL, pitch=PITCH, speed=SPEED, method="strip", n_strips=160)
    for name in ("lift", "thrust", "power"):
        assert np.max(_rel(getattr(coarse, name), getattr(fine, name))) < 1e-8


def test_section75_and_strip_agree_roughly():
    # not a convergence statement: the two span integrations are different models (rigid
    # flapping at the 75 % section vs the elastic shape); their mean lift differs by a few %
    # here because the mean lift is dominated by the steady part, the same for both.
    a = performance(WINGS, MATERIAL, pitch=PITCH, speed=SPEED)
    b = performance(WINGS, MATERIAL, pitch=PITCH, speed=SPEED, method="strip")
    assert np.max(_rel(a.lift, b.lift)) < 0.05
