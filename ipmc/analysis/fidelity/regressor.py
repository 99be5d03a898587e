"""The low fidelity of the multi-fidelity surrogates: the strip theory at any design input.

:func:`strip_values` runs :func:`ipmc.study.cube.evaluate_points` (the solver with the cube's
failure masking) at design inputs of one species, with the total of the strip model (its
friction and suction efficiency) or its inviscid counterpart (friction 0, full suction: the
like-for-like partner of the UVLM's inviscid loads, :func:`ipmc.physics.uvlm.strip_inviscid`).
:class:`StripRegressor` is the ``regressor`` a :class:`~ipmc.analysis.fidelity.
MultiFidelitySurrogate` calls, stored as plain JSON (:meth:`StripRegressor.to_dict`).
"""

from __future__ import annotations

import copy
import dataclasses
import json
from collections.abc import Mapping

import numpy as np

from ipmc.physics.checks import check_choice
from ipmc.study.cube import PERFORMANCE_OUTPUTS, evaluate_points

__all__ = ["INVISCID_AERO", "StripRegressor", "strip_values"]

INVISCID_AERO = {"friction": 0.0, "suction_efficiency": 1.0}
"""``model.aero`` overrides of the strip model's inviscid counterpart (config units)."""

_METHODS = ("section75", "strip")


def strip_values(
    inputs: Mapping[str, np.ndarray],
    spec: Mapping,
    species: str,
    method: str,
    *,
    fixed: Mapping[str, float] | None = None,
    inviscid: bool = False,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Every strip-model output at design inputs of one species, and the invalid reason.

    Parameters
    ----------
    inputs : mapping of str to 1-D array
        Design inputs in the cube's units: inputs of :data:`ipmc.study.experiments.PARAMETERS`
        (absolute, SI), ``voltage`` [V], ``speed`` [m/s], ``pitch`` [deg].
    spec : mapping
        A performance study's specification (``kind``, ``name``, ``model``).
    species : str
        A wing of :data:`ipmc.seed.SPECIES`.
    method : {"section75", "strip"}
        Span integration.
    fixed : mapping, optional
        Inputs held fixed (e.g. ``{"pitch": 6.5}``), broadcast to every point.
    inviscid : bool
        Friction 0 and suction efficiency 1 (:data:`INVISCID_AERO`; a ``suction_efficiency``
        input is then ignored); the stall model stays as the spec sets it.

    Returns
    -------
    (dict of str to ndarray, ndarray of int8)
        :data:`ipmc.study.cube.PERFORMANCE_OUTPUTS` in the cube's units (NaN where invalid) and
        ``invalid_reason`` (:data:`ipmc.study.cube.REASONS`).
    """
    check_choice("method", method, _METHODS)
    points = {k: np.asarray(v, dtype=float) for k, v in inputs.items()}
    n = len(next(iter(points.values())))
    points.update({k: np.full(n, float(v)) for k, v in (fixed or {}).items()})
    if inviscid:
        spec = copy.deepcopy(dict(spec))
        spec["model"]["aero"].update(INVISCID_AERO)
        points.pop("suction_efficiency", None)
    points["species"] = np.full(n, species)
    points["aero_method"] = np.full(n, method)
    return evaluate_points(points, spec)


@dataclasses.dataclass(frozen=True)
class StripRegressor:
    """``f_low(inputs)``: one strip-model output at design inputs (NaN where invalid).

    Attributes
    ----------
    spec : dict
        A performance study's specification (JSON-able; ``kind``, ``name``, ``model``).
    species : str
        A wing of :data:`ipmc.seed.SPECIES`.
    method : str
        ``"section75"`` or ``"strip"``.
    output : str
        A key of :data:`ipmc.study.cube.PERFORMANCE_OUTPUTS` (cube units).
    fixed : dict
        Inputs held fixed, e.g. ``{"pitch": 6.5}`` [deg].
    """

    spec: dict
    species: str
    method: str
    output: str
    fixed: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        check_choice("method", self.method, _METHODS)
        check_choice("output", self.output, tuple(PERFORMANCE_OUTPUTS))

    def evaluate(self, inputs) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """Every output and the invalid reason (:func:`strip_values`, total)."""
        return strip_values(inputs, self.spec, self.species, self.method, fixed=self.fixed)

    def __call__(self, inputs) -> np.ndarray:
        out, reason = self.evaluate(inputs)
        return np.where(reason == 0, out[self.output], np.nan)

    def to_dict(self) -> dict:
        """Plain JSON types (:meth:`from_dict` rebuilds it)."""
        return json.loads(json.dumps(dataclasses.asdict(self)))

    @classmethod
    def from_dict(cls, data: Mapping) -> StripRegressor:
        """The regressor of :meth:`to_dict`."""
        return cls(**{f.name: data[f.name] for f in dataclasses.fields(cls)})
