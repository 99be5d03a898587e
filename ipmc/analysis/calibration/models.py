"""The structural operating point as a vectorized calibration model."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ipmc.analysis.calibration.core import Model
from ipmc.physics.aero import AeroParams
from ipmc.physics.material import IPMC
from ipmc.physics.structure import operating_point
from ipmc.study.adapters import build_physics

__all__ = ["STRUCTURE_OUTPUTS", "structure_model"]

STRUCTURE_OUTPUTS = ("frequency", "tip_deflection", "flapping_angle")
"""Default outputs of :func:`structure_model`."""


def structure_model(
    wing,
    material=None,
    *,
    voltage: float = 1.0,
    outputs: Sequence[str] = STRUCTURE_OUTPUTS,
    **options,
) -> Model:
    """The operating point (:func:`ipmc.physics.structure.operating_point`) as a calibration
    model.

    ``model(params)`` takes Wing/IPMC field arrays of shape ``(m,)`` (over ``wing`` and
    ``material``) and returns ``frequency`` [Hz], ``tip_deflection`` [m] and
    ``flapping_angle`` [rad] of the first-mode peak at ``voltage`` [V], all m sets in one call.
    """
    material = IPMC() if material is None else material
    allowed = {"frequency", "tip_deflection", "flapping_angle", "tip_slope_angle"}
    bad = [o for o in outputs if o not in allowed]
    if bad:
        raise ValueError(f"outputs {bad!r} are not OperatingPoint fields {sorted(allowed)!r}")

    def model(params):
        w, m, aero_over, cond = build_physics(params, wing, material, AeroParams())
        if aero_over or cond:
            raise ValueError(
                f"structure_model takes Wing/IPMC fields only, got {sorted(aero_over | cond)!r}"
            )
        op = operating_point(w, m, voltage=voltage, **options)
        return {o: np.asarray(getattr(op, o)) for o in outputs}

    return model
