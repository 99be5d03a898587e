"""The config section ``design`` (the design search beyond the three species): checks beyond
the JSON schema, the stage's self-contained specification and its chunks.

:func:`check_design` is called by :func:`ipmc.study.config.check_config` after the schema has
filled the defaults; it adds one line per problem (key path, value, what is allowed).
:func:`design_spec` resolves the section into a JSON-able specification (the section, the
``model`` it uses and the uncertain inputs of its robustness study), the input of
:mod:`ipmc.stages.design_search`; :func:`design_part` is the part one job depends on, so that a job
reruns only when what it computes from changes (Snakemake's ``params`` trigger) and a file's
``config_sha256`` says which inputs made it. Light on imports: the Snakefile calls these at
every parse.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path

from ipmc.study.config.errors import ConfigError
from ipmc.study.config.spec import sha256_of
from ipmc.study.formats.design_search import CONDITIONS, GEOMETRY

__all__ = [
    "PARTS",
    "check_design",
    "design_chunks",
    "design_part",
    "design_spec",
    "mf_blocks",
]


_SAMPLE = (
    "method",
    "bounds",
    "objectives",
    "constraints",
    "structure",
    "structure_limits",
    "seed",
    "sample",
    "model",
)
PARTS: Mapping[str, tuple[str, ...]] = {
    "sample": _SAMPLE,
    "polish": (*_SAMPLE, "polish"),
    "lowest_voltage": (
        "method",
        "bounds",
        "constraints",
        "structure",
        "structure_limits",
        "lowest_voltage",
        "species",
        "operating_point",
        "model",
    ),
    "front": (
        *_SAMPLE,
        "polish",
        "robustness",
        "uncertain_inputs",
        "species",
        "operating_point",
    ),
}
PARTS = {
    **PARTS,
    "uvlm": (*PARTS["front"], "uvlm"),
    "mf": (
        "method",
        "bounds",
        "objectives",
        "constraints",
        "structure",
        "structure_limits",
        "model",
        "mf",
    ),
}
"""Job kind -> the keys of :func:`design_spec` it computes from: ``sample`` (chunk jobs, the
merges), ``polish`` (one front), ``lowest_voltage``, ``front`` (robustness, picks, species),
``uvlm`` (the UVLM recheck of the picks: front.nc's part and the UVLM settings), ``mf`` (the
multi-fidelity UVLM-level search: the box, constraints, model and its own section)."""


def _json(obj):
    return json.loads(json.dumps(obj))


MEASURED = "measured"
"""The value of ``design.constraints.max_flapping_angle`` that stands for the linear beam's
measured validity limit (:func:`measured_flapping_limit`)."""

LARGE_AMPLITUDE = "large_amplitude"
"""``design.structure``'s default: the fast large-amplitude model beyond the small-slope
threshold (:data:`ipmc.study.formats.design_search.STRUCTURES`)."""

VALIDITY_LIMIT_FILE = "data/validity_limit.json"
"""The measured limit inside the package (written by ``benchmarks/validity_limit.py``, sealed)."""


def _validity_document() -> tuple[dict, str]:
    """The sealed measurement of :data:`VALIDITY_LIMIT_FILE` and its content hash."""
    path = Path(__file__).resolve().parents[2] / VALIDITY_LIMIT_FILE
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ConfigError(
            [f"design.constraints.max_flapping_angle: {MEASURED!r} reads {path}: {exc}"]
        ) from exc
    # the seal of ipmc.study.io.write_json (that module imports this package, so the rule is
    # applied here): the SHA-256 of the canonical JSON of every other key
    sha = doc.pop("content_sha256", None)
    if sha is None or sha != sha256_of(doc):
        raise ConfigError(
            [
                f"design.constraints.max_flapping_angle: {MEASURED!r} reads {path}, which is "
                "unsealed or changed since benchmarks/validity_limit.py wrote it; restore it "
                "from git or rerun that script"
            ]
        )
    return doc, str(sha)


def measured_flapping_limit() -> tuple[float, str]:
    """The linear beam's measured validity limit [deg] and the content hash of its file.

    The flapping angle at which the linear assumed-modes model's flapping angle is 5 % off the
    geometrically exact Cosserat rod's (PyElastica), measured in vacuo on the three species and
    designs over the design box (docs/model.md, the large-amplitude tier;
    ``benchmarks/validity_limit.py``): ``summary.linear_limit_deg`` of
    :data:`VALIDITY_LIMIT_FILE`, read through the sealed reader.
    """
    doc, sha = _validity_document()
    return float(doc["summary"]["linear_limit_deg"]), sha


def structure_limits() -> dict:
    """The limits of ``design.structure: large_amplitude`` from the sealed measurement.

    ``small_slope_deg``: the linear flapping angle [deg] above which a point is handed to the
    fast model, the linear beam's measured validity limit itself (``summary.linear_limit_deg``,
    where its flapping angle is ``summary.linear_tolerance``, 5 %, off the rod's) [choice]: below
    it the linear beam is within the tolerance the project accepts, so the fast model changes
    only what the linear model cannot answer, and the design stage pays for the fast model only
    there (at a 1 % threshold, 11.1 deg, 6.3 % of the box's points in air would be re-evaluated
    and the design stage's evaluation would cost 4.1 times the linear one's, against the 20
    minutes of the default study: docs/model.md sec. 9.7); ``small_slope_tolerance``: that
    tolerance; ``fast_limit_deg``: the fast model's measured reach (``summary.fast_limit_deg``);
    ``source``: the file and its hash.
    """
    doc, sha = _validity_document()
    summary = doc["summary"]
    return {
        "small_slope_deg": float(summary["linear_limit_deg"]),
        "small_slope_tolerance": float(summary["linear_tolerance"]),
        "fast_limit_deg": float(summary["fast_limit_deg"]),
        "source": f"ipmc/{VALIDITY_LIMIT_FILE} sha256 {sha}",
    }


def design_spec(config: Mapping) -> dict:
    """The ``design`` section of a checked config, with ``model`` and ``uncertain_inputs`` (the
    ``parameters`` of the robustness study; ``{}`` when that study does not exist). A
    ``max_flapping_angle`` of :data:`MEASURED` becomes the measured limit (degrees), with the
    file's hash under ``max_flapping_angle_source``: the linear beam's with ``structure:
    linear``, the fast model's reach with ``structure: large_amplitude`` (whose limits,
    :func:`structure_limits`, are under ``structure_limits``; ``{}`` for ``linear``)."""
    spec = _json(config["design"])
    constraints = spec["constraints"]
    spec.setdefault("structure", LARGE_AMPLITUDE)
    large = spec["structure"] == LARGE_AMPLITUDE
    spec["structure_limits"] = structure_limits() if large else {}
    if constraints.get("max_flapping_angle") == MEASURED:
        if large:  # the fast model's reach
            limits = spec["structure_limits"]
            constraints["max_flapping_angle"] = limits["fast_limit_deg"]
            constraints["max_flapping_angle_source"] = limits["source"]
        else:
            limit, sha = measured_flapping_limit()
            constraints["max_flapping_angle"] = limit
            constraints["max_flapping_angle_source"] = f"ipmc/{VALIDITY_LIMIT_FILE} sha256 {sha}"
    spec.pop("enabled", None)
    study = config["studies"].get(spec["robustness"]["study"]) or {}
    spec["uncertain_inputs"] = _json(study.get("parameters", {}))
    spec["model"] = _json(config["model"])
    return spec


def design_part(spec: Mapping, part: str) -> dict:
    """The keys of ``spec`` that the jobs of kind ``part`` (:data:`PARTS`) compute from."""
    if part not in PARTS:
        raise ValueError(f"part must be one of {sorted(PARTS)}, got {part!r}")
    return {k: spec[k] for k in PARTS[part]}


def geometries_per_chunk(spec: Mapping) -> int:
    """Geometries of one chunk job: ``chunk_size // n_conditions`` (at least 1)."""
    sample = spec["sample"]
    return max(1, sample["chunk_size"] // sample["n_conditions"])


def design_chunks(spec: Mapping) -> int:
    """Number of chunk jobs of the sample (the last one may hold fewer geometries)."""
    return math.ceil(spec["sample"]["n_geometries"] / geometries_per_chunk(spec))


def mf_blocks(spec: Mapping, round_: int) -> int:
    """UVLM jobs of round ``round_`` of the multi-fidelity search (0: its initial and held-out
    points; then one batch per round), ``points_per_job`` runs each."""
    mf = spec["mf"]
    n = mf["n_initial"] + mf["n_holdout"] if int(round_) == 0 else mf["batch_size"]
    return math.ceil(n / mf["points_per_job"])


def _is_power_of_two(n: int) -> bool:
    return n >= 1 and n & (n - 1) == 0


def _check_counts(design: Mapping, free: set[str], problems: list[str]) -> None:
    sample = design["sample"]
    for key, names in (("n_geometries", GEOMETRY), ("n_conditions", CONDITIONS)):
        n = sample[key]
        if not free & set(names) and n != 1:
            problems.append(
                f"design.sample.{key}: {n} - every variable of {', '.join(names)} is fixed "
                "(min == max); allowed: 1"
            )
        elif sample["design"] == "sobol" and not _is_power_of_two(n):
            m = n.bit_length() - 1
            problems.append(
                f"design.sample.{key}: {n} - design 'sobol' needs a power of two (e.g. "
                f"{2**m} or {2 ** (m + 1)}); use design 'lhs' or 'random' otherwise"
            )
    n_c = sample["n_conditions"]
    if sample["chunk_size"] % n_c:
        k = max(1, round(sample["chunk_size"] / n_c))
        problems.append(
            f"design.sample.chunk_size: {sample['chunk_size']} is not a multiple of "
            f"n_conditions = {n_c} (a chunk holds whole geometries); allowed: e.g. {k * n_c}"
        )
    robust = design["robustness"]
    if robust["design"] == "sobol" and not _is_power_of_two(robust["n_samples"]):
        problems.append(
            f"design.robustness.n_samples: {robust['n_samples']} - design 'sobol' needs a "
            "power of two; use design 'lhs' or 'random' otherwise"
        )


def check_design(config: Mapping, problems: list[str], *, max_chunks: int) -> None:
    """Append the problems of the ``design`` section that JSON schema cannot express."""
    design = config.get("design")
    if not isinstance(design, Mapping) or not design.get("enabled", True):
        return
    mc = sorted(k for k, v in config["studies"].items() if v.get("kind") == "monte_carlo")
    study = design["robustness"]["study"]
    if study not in mc:
        problems.append(
            f"design.robustness.study: {study!r} - must name a monte_carlo study of `studies` "
            f"(its uncertain inputs are drawn); allowed: {', '.join(mc) or '(none defined)'}, "
            "or set design.enabled: false"
        )
    free = set()
    for name, pair in design["bounds"].items():
        if pair["min"] > pair["max"]:
            problems.append(
                f"design.bounds.{name}: min = {pair['min']} > max = {pair['max']}; allowed: "
                "min < max (or min == max to fix the variable)"
            )
        elif pair["min"] < pair["max"]:
            free.add(name)
    if not free:
        problems.append("design.bounds: every variable is fixed; allowed: at least one min < max")
    large = design.get("structure", LARGE_AMPLITUDE) == LARGE_AMPLITUDE
    if large and design["method"] != "section75":
        problems.append(
            f"design.method: {design['method']!r} with design.structure: {LARGE_AMPLITUDE!r} - "
            "the fast large-amplitude model gives the flapping angle and frequency, not the "
            "elastic shape; allowed: method section75, or structure linear"
        )
    outputs = [o["output"] for o in design["objectives"]]
    if len(set(outputs)) != len(outputs):
        problems.append(f"design.objectives: {outputs} - allowed: two distinct outputs")
    _check_counts(design, free, problems)
    sample = design["sample"]
    if not sample["chunk_size"] % sample["n_conditions"]:
        chunks = design_chunks({"sample": sample})
        if chunks > max_chunks:
            problems.append(
                f"design.sample.chunk_size: {sample['chunk_size']} makes {chunks} chunk jobs; "
                f"allowed: at most {max_chunks}"
            )
    speeds = design["operating_point"]["speed"]
    missing = [s for s in design["species"] if s not in speeds]
    if missing:
        problems.append(
            f"design.operating_point.speed: no speed for {', '.join(missing)}; allowed: a "
            "speed [m/s] for every species in design.species"
        )
