"""Calibration recovers known parameters from targets the model itself produced.

Two models, the two a calibration must be shown on: a fully analytic toy (power laws, exact
optimum known), and the structure (:func:`ipmc.physics.structure.operating_point`: first-mode
peak frequency and tip deflection at 1 V) of two seed species fitted jointly for Young's modulus
and the strain scale. Targets are the model's own outputs at known "true" parameters, so the
truth is an exact zero-residual optimum; tolerance 1e-3 relative (the required recovery), far
above the optimizer's tolerance (1e-10 on the cost) and the peak search's ``rtol`` (1e-8), far
below the 10-100 % errors of a fit that went to a wrong optimum.

Inconsistent targets: the peak frequency of a cantilever is proportional to ``sqrt(Y)``
(model.md sec. 1, ``f_n = lambda_n^2/(2 pi L^2) sqrt(Y h^2/(12 rho))``, up to the small
electromechanical stiffening), so two species whose frequencies were produced with moduli
``Y1 != Y2`` cannot both be matched by one ``Y``: with equal log weights the joint optimum is
the geometric mean ``sqrt(Y1 Y2)`` and the two log residuals are ``-+ log(Y2/Y1)/4``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ipmc.analysis.calibration import (
    FitParameter,
    Target,
    calibrate,
    calibrate_joint,
    consistency_verdict,
    structure_model,
)
from ipmc.seed import SPECIES

TRUE = {"youngs_modulus": 7.3e8, "strain_scale": 1.7e-5}
PARAMS = [
    FitParameter("youngs_modulus", 1e8, 3e9, initial=4.546e8),
    FitParameter("strain_scale", 1e-6, 1e-4, initial=1e-5),
]
PAIR = ("aeshna_multicolor", "sympetrum_frequens")


def _as_sets(values):
    return {k: np.array([v]) for k, v in values.items()}


def test_analytic_toy_recovery():
    # y1 = a^2 b, y2 = a / b, y3 = a + c (c linear parameter)
    truth = {"a": 3.2, "b": 0.45, "c": 0.8}

    def toy(p):
        return {"y1": p["a"] ** 2 * p["b"], "y2": p["a"] / p["b"], "y3": p["a"] + p["c"]}

    targets = [
        Target("y1", 3.2**2 * 0.45),
        Target("y2", 3.2 / 0.45),
        Target("y3", 4.0),
    ]
    params = [
        FitParameter("a", 0.1, 10),
        FitParameter("b", 0.01, 5),
        FitParameter("c", 0, 2, "linear"),
    ]
    r = calibrate(toy, params, targets, n_starts=4, seed=1)
    for k, v in truth.items():
        assert r["parameters"][k]["value"] == pytest.approx(v, rel=1e-3)
    assert r["cost"] < 1e-12


@pytest.fixture(scope="module")
def structure_targets():
    models = {s: structure_model(SPECIES[s], outputs=("frequency", "tip_deflection")) for s in PAIR}
    targets = {}
    for s, m in models.items():
        out = m(_as_sets(TRUE))
        targets[s] = [Target(k, float(out[k][0])) for k in ("frequency", "tip_deflection")]
    return models, targets


def test_structure_joint_recovery(structure_targets):
    models, targets = structure_targets
    r = calibrate_joint(models, PARAMS, targets, n_starts=2, seed=0)
    for k, v in TRUE.items():
        assert r["parameters"][k]["value"] == pytest.approx(v, rel=1e-3)
        assert r["parameters"][k]["se_status"] == "ok"
    assert r["cost"] < 1e-12
    for entry in r["targets"].values():
        assert entry["ratio"] == pytest.approx(1.0, rel=1e-6)


def test_structure_per_species_recovery(structure_targets):
    models, targets = structure_targets
    s = PAIR[1]
    r = calibrate(models[s], PARAMS, targets[s], n_starts=2, seed=0)
    # two targets, two parameters: exactly determined, no residual variance (se NaN)
    for k, v in TRUE.items():
        assert r["parameters"][k]["value"] == pytest.approx(v, rel=1e-3)
    assert r["dof"] == 0 and r["parameters"]["youngs_modulus"]["se_status"] == "underdetermined"


def test_inconsistent_frequencies_leave_the_predicted_residual():
    y1, y2 = 4.0e8, 1.2e9
    models, targets = {}, {}
    for s, y in zip(PAIR, (y1, y2), strict=True):
        models[s] = structure_model(SPECIES[s], outputs=("frequency",))
        f = float(models[s](_as_sets({"youngs_modulus": y}))["frequency"][0])
        targets[s] = [Target("frequency", f)]
    joint = calibrate_joint(models, PARAMS[:1], targets, n_starts=2)
    expected = math.log(y2 / y1) / 4.0
    r1 = joint["by_group"][PAIR[0]]["frequency"]["residual"]
    r2 = joint["by_group"][PAIR[1]]["frequency"]["residual"]
    # the residual is not zero, and is what the sqrt(Y) law predicts (to the 2 % that the
    # electromechanical stiffening changes the exponent 1/2)
    assert joint["cost"] > 0.01
    assert r1 == pytest.approx(expected, rel=0.02) and r2 == pytest.approx(-expected, rel=0.02)
    y_joint = joint["parameters"]["youngs_modulus"]["value"]
    assert y_joint == pytest.approx(math.sqrt(y1 * y2), rel=0.02)
    verdict = consistency_verdict(joint)
    assert verdict["max_factor_off"] == pytest.approx(math.exp(expected), rel=0.01)
