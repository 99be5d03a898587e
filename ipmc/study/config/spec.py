"""Study specifications and their hashes.

:func:`study_spec` resolves one study of a checked config into a self-contained, canonical,
JSON-able specification (the study's section plus the part of the ``model`` section it uses):
the input of :mod:`ipmc.study.experiments` and :mod:`ipmc.study.cube`; without its chunking
(:func:`result_spec`) it is what ``config_sha256`` (:func:`sha256_of` of
:func:`canonical_json`) hashes and what the jobs' ``params`` hold. :func:`enabled_studies`,
:func:`study_names` and :func:`name_regex` give the workflow its studies and wildcards.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Mapping

from ipmc.study.experiments import axis_values

__all__ = [
    "EXECUTION_KEYS",
    "canonical_json",
    "enabled_studies",
    "name_regex",
    "result_spec",
    "sha256_of",
    "study_names",
    "study_spec",
]


def canonical_json(obj) -> str:
    """Canonical JSON: sorted keys, no whitespace, ASCII (the input of ``config_sha256``)."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def sha256_of(obj) -> str:
    """SHA-256 hex digest of :func:`canonical_json` of ``obj``."""
    return hashlib.sha256(canonical_json(obj).encode("ascii")).hexdigest()


def _json_roundtrip(obj):
    """Plain JSON types (Snakemake may hand OrderedDicts)."""
    return json.loads(json.dumps(obj))


EXECUTION_KEYS = ("chunk_size",)
"""Keys of a study specification that say how its jobs run, never what they compute: left out
of :func:`result_spec` (the cubes' ``config_sha256`` and the jobs' rerun triggers)."""

# The axes of each kind ({values} | {min, max, step} | {min, max, num[, scale]}) and the part of
# the `model` section each kind's physics reads (None: all of it; performance() takes n_strips
# for every method, and the surrogate and sensitivity stages run the monte_carlo spec with
# their own method).
_AXES = {
    "frequency_response": ("frequency",),
    "operating_grid": ("voltage", "pitch", "speed"),
    "material_sweeps": (),
    "monte_carlo": ("voltage", "pitch", "speed"),
}
_MODEL_KEYS = {"frequency_response": ("n_modes", "material")}

# mappings whose key order is meaningful (the columns of a Monte-Carlo or Sobol design, the
# cases of a sweep; the distributions' wording follows their keys): kept as written, with all
# they hold; every other mapping of a spec is sorted by key
_ORDERED = ("parameters",)


def _axis_as_values(axis: Mapping) -> dict:
    return {"values": axis_values(axis).tolist()}


def _sorted_keys(obj, keep_order: bool = False):
    if isinstance(obj, Mapping):
        keys = list(obj) if keep_order else sorted(obj)
        return {k: _sorted_keys(obj[k], keep_order or k in _ORDERED) for k in keys}
    if isinstance(obj, list):
        return [_sorted_keys(v, keep_order) for v in obj]
    return obj


def study_spec(config: Mapping, name: str) -> dict:
    """Self-contained, canonical specification of study ``name`` of a checked config.

    The study's section (defaults filled) with its ``name``, the resolved default of
    ``one_at_a_time`` (material sweeps) and the part of the ``model`` section its kind uses
    (a ``frequency_response`` study: ``n_modes`` and ``material``). Canonical, so that equal
    studies give equal specifications (and Snakemake's ``params`` rerun trigger fires only when
    a result changes): every axis as ``{"values": [...]}`` (the values
    :func:`ipmc.study.experiments.axis_values` gives for any of its forms), keys sorted except in
    ``parameters`` (whose order sets the design's columns), ``enabled`` and the ``execution``
    knobs left out. ``chunk_size`` stays (the design's chunking); :func:`result_spec` drops it.
    """
    study = _json_roundtrip(config["studies"][name])
    kind = study["kind"]
    if kind == "material_sweeps":
        study.setdefault("one_at_a_time", list(study["parameters"]))
        for setting in study["parameters"].values():
            mode, axis = next(iter(setting.items()))
            setting[mode] = _axis_as_values(axis)
    for key in _AXES[kind]:
        if isinstance(study.get(key), Mapping):
            study[key] = _axis_as_values(study[key])
    study.pop("enabled", None)
    model = _json_roundtrip(config["model"])
    if kind in _MODEL_KEYS:
        model = {k: model[k] for k in _MODEL_KEYS[kind]}
    return _sorted_keys({**study, "name": name, "model": model})


def result_spec(spec: Mapping) -> dict:
    """``spec`` without its :data:`EXECUTION_KEYS`: what determines a study's results (the
    cubes' ``config_sha256`` hashes it; the jobs take it as their ``params``)."""
    return {k: v for k, v in spec.items() if k not in EXECUTION_KEYS}


def enabled_studies(config: Mapping, kind: str | None = None) -> list[str]:
    """Names of the enabled studies (of one ``kind``), in config order."""
    return [n for n in study_names(config, kind) if config["studies"][n].get("enabled", True)]


def study_names(config: Mapping, kind: str | None = None) -> list[str]:
    """Names of every study (of one ``kind``), enabled or not, in config order."""
    return [n for n, s in config["studies"].items() if kind is None or s["kind"] == kind]


def name_regex(names) -> str:
    """A wildcard constraint matching exactly ``names`` (and nothing when empty)."""
    return "|".join(re.escape(n) for n in names) if names else "(?!x)x"
