"""The files of the calibration stage (``results/calibration/``): the JSON keys their writer
(:mod:`ipmc.stages.calibration`) and their reader (:mod:`ipmc.report`) share."""

from __future__ import annotations

__all__ = ["JOINT_KEY", "PER_SPECIES_KEY"]

PER_SPECIES_KEY = "per_species"
"""Key of the per-species fits (``{species: result}``) in ``per_species.json``."""

JOINT_KEY = "joint"
"""Key of the joint fit (with ``by_group`` and ``verdict``) in ``joint.json``."""
