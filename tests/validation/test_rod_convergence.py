"""Convergence of the rod in elements, time step, cycles and its stiffness/inertia ratios.

The measure is the complex first harmonic of the tip at Anax's linear resonance and a small
drive (linear flapping angle 0.5 deg): near resonance it is the most sensitive reading of the
rod's first mode (a 1e-3 shift of the resonance turns its phase by 2e-3 / eta = 0.044 rad).
Reference values are the rod's own finer runs, never the function under test at the same
settings.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ipmc.physics import rod
from ipmc.physics.material import IPMC
from ipmc.physics.structure import operating_point
from ipmc.seed import SPECIES

pytestmark = pytest.mark.slow

ANAX = SPECIES["anax_parthenope_julius"]
BASE = rod.RodSettings(n_elements=12, n_cycles=6)


@pytest.fixture(scope="module")
def drive():
    voltage = 0.5 / 7.62  # about 0.5 deg of linear flapping angle (7.62 deg at 1 V)
    lin = operating_point(ANAX, IPMC(), voltage)
    return float(lin.frequency), voltage, lin


_RUNS: dict = {}


def _run(drive, settings):
    """One run from the linear model's periodic state (cached: BASE is shared)."""
    if settings in _RUNS:
        return _RUNS[settings]
    f, voltage, lin = drive
    theta = lin.response.slope(rod.element_centres(ANAX, settings))[None, :]
    run = rod.rod_response(ANAX, IPMC(), f, voltage, settings=settings, initial=((1,), theta))
    _RUNS[settings] = run
    return run


def test_the_rod_converges_at_second_order_in_the_elements(drive):
    w = {n: _run(drive, dataclasses.replace(BASE, n_elements=n)).tip_deflection
         for n in (8, 12, 16)}  # fmt: skip
    coarse, fine = abs(w[8] - w[12]), abs(w[12] - w[16])
    # second order: the differences scale as (n - 1)^-2; (1/7^2 - 1/11^2) / (1/11^2 - 1/15^2)
    # = 2.4 for a second-order error, 1.5 for a first-order one
    assert coarse / fine > 2.0


def test_the_time_step_is_converged(drive):
    a = _run(drive, BASE).tip_deflection
    b = _run(drive, dataclasses.replace(BASE, courant=0.35)).tip_deflection
    # position Verlet is second order and the step about 1e-4 of the period: 1e-3 of |W|
    # (a resonance shift of 2e-5) is the bar below which the step does not matter
    assert abs(a - b) / abs(b) < 1e-3


def test_the_extrapolated_steady_state_does_not_depend_on_the_cycles(drive):
    a = _run(drive, BASE).tip_deflection
    b = _run(drive, dataclasses.replace(BASE, n_cycles=9)).tip_deflection
    # Aitken's limit from 6 and from 9 cycles; the raw cycle changes by ~3 % per cycle here
    assert abs(a - b) / abs(b) < 2e-3


def test_the_softened_axial_and_shear_response_and_raised_rotary_inertia_are_small(drive):
    """The stiffness and inertia ratios of rod.RodSettings against ratios halved (twice
    closer to the plate): the resonance moves by 0.8e-3 (measured), half the ratios' whole
    effect, which is linear in them: 1.6e-3, a third of the 5e-3 resonance tolerance, and
    divided out of every comparison at large amplitude (ipmc.analysis.beam_validity)."""
    a = _run(drive, BASE)
    closer = dataclasses.replace(BASE, axial_ratio=BASE.axial_ratio / 2,
                                 shear_ratio=BASE.shear_ratio / 2,
                                 rotary_ratio=BASE.rotary_ratio / 2)  # fmt: skip
    b = _run(drive, closer)
    eta = float(IPMC().loss_factor)
    # a resonance shift delta turns the near-resonant phase by about 2 delta / eta
    shift = np.angle(a.tip_deflection / b.tip_deflection) * eta / 2
    assert -1.2e-3 < shift < -0.4e-3  # lower with the ratios (rotary inertia, soft shear)
