"""The study as the report reads it: every file loaded through its producer's names.

:func:`load_study` reads the stages' files (cubes, uncertainty, sensitivity, surrogate audits,
calibration, reproduction, mode shapes, Snakemake benchmark tables) into a :class:`Study`.
Nothing here guesses a layout: the names of variables, dimensions, attributes and JSON keys
are the producers' own constants and registries: the file formats of :mod:`ipmc.study.formats`
(which the stages write through), ``ipmc.study.cube``, ``ipmc.study.experiments`` and
``ipmc.analysis.*``, each checked once, at import, by :func:`_produced`; a name that a producer
no longer writes fails there, naming the producer. Nothing here imports :mod:`ipmc.stages`.

The selection helpers at the end pick points of a file by coordinate value (nearest grid
value) and lines along one dimension with the invalid points masked; the report's operating
point is the seed's (:data:`SEED_POINT`).
"""

from __future__ import annotations

import csv
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from ipmc.analysis import uncertainty as unc
from ipmc.analysis.sensitivity import (
    INDEX_DIM,
    INDEX_LONG_NAMES,
    INPUT_DIM,
    MAP_TARGET_ATTR,
    MORRIS_INDICES,
    TARGET_DIM,
)
from ipmc.analysis.surrogate import META_KEY
from ipmc.physics.wing import METHODS
from ipmc.report.units import convert
from ipmc.seed import SweepSettings
from ipmc.study.cube import FREQUENCY_OUTPUTS, PERFORMANCE_OUTPUTS, VALID
from ipmc.study.experiments import CONDITIONS
from ipmc.study.formats import design_search as design_format
from ipmc.study.formats import fidelity as fidelity_format
from ipmc.study.formats import sensitivity as sensitivity_format
from ipmc.study.io import load_netcdf, open_netcdf, read_json

__all__ = [
    # the sections read the producers' names from here (dims and attrs re-exported)
    "BEAM_VALIDITY",
    "BUDGET",
    "DESIGN",
    "DESIGN_ATTR",
    "DESIGN_FRONTS",
    "DESIGN_PICKS",
    "DESIGN_SPECIES_PREFIX",
    "DESIGN_UVLM",
    "DESIGN_UVLM_VAR",
    "DESIGN_VAR",
    "DIRECT",
    "DIRECT_CONF",
    "FLAPPING_ANGLE",
    "FLAPPING_FREQUENCY",
    "FREQUENCY",
    "INDEX_DIM",
    "INPUT_DIM",
    "INPUT_KEYS",
    "LIFT",
    "MAP_TARGET_ATTR",
    "METHOD",
    "MORRIS_MU_STAR",
    "MORRIS_SIGMA",
    "NET_LIFT",
    "PITCH",
    "POWER",
    "S1",
    "S1_CONF",
    "SAMPLE",
    "SEED_METHOD",
    "SEED_POINT",
    "SPECIES",
    "SPEED",
    "ST",
    "STATISTIC",
    "STRIP_METHOD",
    "ST_CONF",
    "SURROGATE_LOWER",
    "SURROGATE_MEAN",
    "SURROGATE_Q2",
    "SURROGATE_Q2_GLOBAL",
    "SURROGATE_Q2_LOCAL",
    "SURROGATE_UPPER",
    "SURROGATE_VARIANCE_RATIO",
    "SURROGATE_VAR_GP",
    "SURROGATE_VAR_MC",
    "TARGET_DIM",
    "THRUST",
    "TIP_AMPLITUDE",
    "VOLTAGE",
    "Study",
    "complete",
    "coord",
    "coord_value",
    "index_of",
    "left_out",
    "line",
    "load_study",
    "seed_selection",
    "select",
    "species_of",
]

# --------------------------------------------------------------------------------------------
# the producers' names
# --------------------------------------------------------------------------------------------


def _produced(name: str, registry, producer: str) -> str:
    """``name``, after checking that ``producer`` still writes it (``registry`` holds it)."""
    if name not in registry:
        raise ImportError(
            f"ipmc.report reads {name!r} from {producer}, which now writes {sorted(registry)}; "
            "update the name in ipmc/report/reader.py"
        )
    return name


_DESIGN = "ipmc.study.experiments.CONDITIONS"
SPECIES = _produced("species", CONDITIONS, _DESIGN)
METHOD = _produced("aero_method", CONDITIONS, _DESIGN)
VOLTAGE = _produced("voltage", CONDITIONS, _DESIGN)
PITCH = _produced("pitch", CONDITIONS, _DESIGN)
SPEED = _produced("speed", CONDITIONS, _DESIGN)
FREQUENCY = _produced("frequency", CONDITIONS, _DESIGN)
SAMPLE = _produced("sample", CONDITIONS, _DESIGN)

_PERF = "ipmc.study.cube.PERFORMANCE_OUTPUTS"
LIFT = _produced("lift", PERFORMANCE_OUTPUTS, _PERF)
THRUST = _produced("thrust", PERFORMANCE_OUTPUTS, _PERF)
NET_LIFT = _produced("net_lift_pair", PERFORMANCE_OUTPUTS, _PERF)
FLAPPING_FREQUENCY = _produced("frequency", PERFORMANCE_OUTPUTS, _PERF)
FLAPPING_ANGLE = _produced("flapping_angle", PERFORMANCE_OUTPUTS, _PERF)
POWER = _produced("power", PERFORMANCE_OUTPUTS, _PERF)
BUDGET = tuple(
    _produced(name, PERFORMANCE_OUTPUTS, _PERF)
    for name in ("power_actuator", "power_structural", "power_aeroelastic")
)
"""The energy budget of the wing: actuator = material + air (docs/model.md sec. 3.8.5)."""
STRIP_METHOD = _produced("strip", METHODS, "ipmc.physics.wing.METHODS")
"""The elastic span integration, whose input power closes the energy budget."""
TIP_AMPLITUDE = _produced(
    "tip_deflection_amplitude", FREQUENCY_OUTPUTS, "ipmc.study.cube.FREQUENCY_OUTPUTS"
)

SEED_METHOD = _produced("section75", METHODS, "ipmc.physics.wing.METHODS")
"""The seed's span integration (rigid flapping, a strip at 75 % span)."""

_SOBOL = "ipmc.analysis.sensitivity.INDEX_LONG_NAMES"
S1, S1_CONF = (
    _produced("S1", INDEX_LONG_NAMES, _SOBOL),
    _produced("S1_conf", INDEX_LONG_NAMES, _SOBOL),
)
ST, ST_CONF = (
    _produced("ST", INDEX_LONG_NAMES, _SOBOL),
    _produced("ST_conf", INDEX_LONG_NAMES, _SOBOL),
)
# the surrogate part of the sensitivity file: its format's names (ipmc.study.formats.sensitivity,
# written by ipmc.stages.sensitivity_surrogate; the facts of ipmc.report.sensitivity_facts read
# the same)
_surrogate_part = sensitivity_format
DIRECT, DIRECT_CONF = _surrogate_part.DIRECT, _surrogate_part.DIRECT_CONF
"""The solver's S1/ST on the ``index`` dim and their bootstrap half-widths."""
_POSTERIOR = _surrogate_part.POSTERIOR_VARIABLES
SURROGATE_MEAN, SURROGATE_LOWER, SURROGATE_UPPER = (
    _POSTERIOR[k] for k in ("mean", "lower", "upper")
)
"""The surrogate's posterior mean index and its interval (GP and Monte-Carlo error)."""
SURROGATE_VAR_GP, SURROGATE_VAR_MC = _POSTERIOR["var_gp"], _POSTERIOR["var_mc"]
"""The GP and the Monte-Carlo parts of the variance of the surrogate's index."""
SURROGATE_Q2, SURROGATE_VARIANCE_RATIO = _surrogate_part.Q2, _surrogate_part.VARIANCE_RATIO
SURROGATE_Q2_GLOBAL = _surrogate_part.Q2_BY_SOURCE["global"]
SURROGATE_Q2_LOCAL = _surrogate_part.Q2_BY_SOURCE["local"]
_MORRIS = "ipmc.analysis.sensitivity.MORRIS_INDICES"
MORRIS_MU_STAR = sensitivity_format.prefixed_name(
    sensitivity_format.MORRIS_PREFIX, _produced("mu_star", MORRIS_INDICES, _MORRIS)
)
MORRIS_SIGMA = sensitivity_format.prefixed_name(
    sensitivity_format.MORRIS_PREFIX, _produced("sigma", MORRIS_INDICES, _MORRIS)
)
STATISTIC = unc.STATISTIC
_FIDELITY = "ipmc.study.formats.fidelity"
FIDELITY_SPECIES_ATTR = _produced("species", fidelity_format.CUBE_ATTRS, f"{_FIDELITY}.CUBE_ATTRS")
FIDELITY_SOBOL_MARK = fidelity_format.INTERVAL_STATUS
"""A variable only the UVLM-level Sobol files hold (:mod:`ipmc.stages.fidelity_sobol`)."""
FIDELITY_POINTS_FILE = fidelity_format.POINTS_FILE
FIDELITY_POINTS_FORMAT = fidelity_format.POINTS_FORMAT

DESIGN = "design"
"""Input key of the design stage's ``front.nc``
(:func:`ipmc.stages.design_search.run_design_front`)."""
_FRONT = "ipmc.study.formats.design_search.FRONT_NAMES"
DESIGN_VAR: Mapping[str, str] = {
    n: _produced(n, design_format.FRONT_NAMES, _FRONT) for n in design_format.FRONT_NAMES
}
"""front.nc's variables by name (each checked against the producer's registry)."""
_FRONT_ATTRS = "ipmc.study.formats.design_search.FRONT_ATTRS"
DESIGN_ATTR: Mapping[str, str] = {
    n: _produced(n, design_format.FRONT_ATTRS, _FRONT_ATTRS) for n in design_format.FRONT_ATTRS
}
"""front.nc's global attrs by name."""
DESIGN_FRONTS = tuple(
    _produced(n, design_format.FRONTS, "ipmc.study.formats.design_search.FRONTS")
    for n in ("self_propelled", "towed")
)
"""The fronts along front.nc's ``front`` dim: the main (thrust >= 0) one first, then towed."""
DESIGN_PICKS = tuple(design_format.PICKS)
"""The picks along front.nc's ``pick`` dim (:data:`ipmc.study.formats.design_search.PICKS`)."""
DESIGN_SPECIES_PREFIX = design_format.SPECIES_PREFIX
DESIGN_UVLM = "design_uvlm"
BEAM_VALIDITY = "beam_validity"
"""The linear beam's measured validity limit against the Cosserat rod (the package's
``ipmc/data/validity_limit.json``, sealed; written by ``benchmarks/validity_limit.py``):
read from the installed package when the inputs do not name it (it is package data, not a
pipeline file, so the report rule's code hash covers it: ipmc.study.codehash)."""

_BEAM_VALIDITY_FILE = "data/validity_limit.json"
"""The package's file of :data:`BEAM_VALIDITY`, relative to the ``ipmc`` package."""
"""Input key of the UVLM recheck of the picks, ``uvlm.nc``
(:mod:`ipmc.stages.design_search_uvlm`)."""
_UVLM = "ipmc.study.formats.design_search.UVLM_NAMES"
DESIGN_UVLM_VAR: Mapping[str, str] = {
    n: _produced(n, design_format.UVLM_NAMES, _UVLM) for n in design_format.UVLM_NAMES
}
"""uvlm.nc's variables by name."""
_VERIFIED = "ipmc.study.formats.design_search.VERIFIED_NAMES"
DESIGN_VERIFIED_VAR: Mapping[str, str] = {
    n: _produced(n, design_format.VERIFIED_NAMES, _VERIFIED) for n in design_format.VERIFIED_NAMES
}
"""front.nc's variables of the UVLM-level search by name."""

SWEEPS = SweepSettings()
REFERENCE_VOLTAGE = 1.0
"""The seed's drive amplitude for its comparison [V] (seed sec. 4: "at 1 V")."""

SEED_POINT: Mapping[str, object] = {
    METHOD: SEED_METHOD,
    VOLTAGE: REFERENCE_VOLTAGE,
    PITCH: SWEEPS.speed_sweep_pitch_deg,
    SPEED: SWEEPS.pitch_sweep_speed,
}
"""The seed's conditions, in the units of :data:`ipmc.study.experiments.CONDITIONS`: the speed
sweep's pitch and the pitch sweep's speed (:class:`ipmc.seed.SweepSettings`), 1 V, section75.
A file's nearest grid values are used (and printed beside every number)."""

# --------------------------------------------------------------------------------------------
# inputs
# --------------------------------------------------------------------------------------------

CUBE_KINDS = ("frequency_response", "operating_grid", "material_sweeps", "monte_carlo")

INPUT_KEYS = (
    "cubes",
    *CUBE_KINDS,
    "uncertainty",
    "sensitivity",
    "sensitivity_maps",
    "surrogates",
    "fidelity",
    "fidelity_sobol",
    "fidelity_points",
    "calibration",
    "calibration_per_species",
    "calibration_joint",
    "reproduction",
    "mode_shapes",
    DESIGN,
    DESIGN_UVLM,
    BEAM_VALIDITY,
    "benchmarks",
)
"""Recognised keys of ``inputs``; per-species keys take a list of files (or a folder).
``cubes`` takes any list of study cubes, each filed under its ``study_kind`` attribute (a cube
named after its kind wins); ``reproduction`` takes the comparison (.json) and the mode shapes
(.nc); ``calibration`` takes ``per_species.json`` and ``joint.json``."""

PER_FILE_KEYS = (
    "uncertainty",
    "sensitivity",
    "sensitivity_maps",
    "surrogates",
    "fidelity",
    "fidelity_sobol",
    "fidelity_points",
)

STUDY_KEYS: Mapping[str, str] = {
    "frequency_response": "frequency_response",
    "operating_grid": "operating_grid",
    "monte_carlo": "monte_carlo",
    "uncertainty": "monte_carlo",
    "sensitivity": "sensitivity",
    "surrogates": "surrogates",
    "fidelity": "fidelity",
    "fidelity_sobol": "fidelity",
    "fidelity_points": "fidelity",
    "calibration": "calibration",
    "reproduction": "reproduction",
    DESIGN: "design",
    DESIGN_UVLM: "design",
}
"""Which config key switches each input (``config[key]["enabled"]`` or
``config["studies"][key]["enabled"]``)."""


@dataclass
class Study:
    """Everything the report reads, loaded in memory, with the path of each file.

    ``datasets`` maps a file key (``"operating_grid"``, ``"uncertainty/<species>"``,
    ``"sensitivity/<species>"``, ``"sensitivity_maps/<species>"``, ``"mode_shapes"``) to an
    :class:`xarray.Dataset`, ``documents`` (``"reproduction"``, ``"calibration_joint"``,
    ``"surrogates/<species>/<target>"``...) to a parsed JSON document; ``paths`` maps the same
    keys to the files; ``missing`` lists requested inputs whose file did not exist.
    """

    config: Mapping
    report_dir: Path
    datasets: dict[str, xr.Dataset] = field(default_factory=dict)
    documents: dict[str, object] = field(default_factory=dict)
    paths: dict[str, Path] = field(default_factory=dict)
    benchmarks: dict[str, dict] = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)
    missing: list[str] = field(default_factory=list)

    def ds(self, key: str) -> xr.Dataset | None:
        """The dataset of file ``key``, or None."""
        return self.datasets.get(key)

    def doc(self, key: str):
        """The JSON document of file ``key``, or None."""
        return self.documents.get(key)

    def keyed(self, prefix: str) -> dict[str, str]:
        """``{name: key}`` of the per-species files ``prefix/name``, sorted by name."""
        found = {
            k.split("/", 1)[1]: k
            for k in {**self.datasets, **self.documents}
            if k.startswith(prefix + "/")
        }
        return dict(sorted(found.items()))

    def rel(self, key: str) -> str:
        """Path of file ``key`` relative to the report folder (for ``data-source``)."""
        return Path(os.path.relpath(self.paths[key], self.report_dir)).as_posix()

    def shown_path(self, key: str) -> str:
        """Path of file ``key`` as shown to the reader (relative to the working directory)."""
        path = Path(self.paths[key])
        try:
            return path.resolve().relative_to(Path.cwd().resolve()).as_posix()
        except ValueError:
            return path.as_posix()

    def enabled(self, name: str) -> bool:
        """Whether the config enables input ``name``; inputs the config does not name: True."""
        key = STUDY_KEYS.get(name, name)
        block = self.config.get(key)
        if isinstance(block, Mapping) and "enabled" in block:
            return bool(block["enabled"])
        studies = self.config.get("studies")
        if isinstance(studies, Mapping) and key in studies:
            val = studies[key]
            return bool(val.get("enabled", True) if isinstance(val, Mapping) else val)
        return True


def left_out(study: Study, needs: Sequence[str]) -> str | None:
    """The note of a section whose required inputs are disabled or missing, else None."""
    disabled = [n for n in needs if not study.enabled(n)]
    if disabled:
        names = ", ".join(STUDY_KEYS.get(n, n) for n in disabled)
        return f"left out: study {names} is disabled in the config"
    absent = [
        n
        for n in needs
        if n not in study.datasets and n not in study.documents and not study.keyed(n)
    ]
    if absent:
        return f"left out: input {', '.join(absent)} was not produced by this run"
    return None


def _as_list(value) -> list[Path]:
    if value is None:
        return []
    if isinstance(value, str | os.PathLike):
        p = Path(value)
        if p.is_dir():
            return sorted(q for q in p.rglob("*") if q.suffix in (".nc", ".json", ".tsv"))
        return [p]
    return [Path(v) for v in value]


def _open_nc(path: Path) -> xr.Dataset:
    return load_netcdf(path)  # verified: a damaged input fails the report in one line


def _read_benchmark(path: Path) -> dict:
    """Sum of wall and CPU time [s] and the largest RSS [MB] of a Snakemake benchmark table."""
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh, delimiter="\t"))
    out: dict = {"jobs": len(rows)}
    for col in ("s", "max_rss", "cpu_time"):
        vals = []
        for r in rows:
            try:
                vals.append(float(r[col]))
            except (KeyError, TypeError, ValueError):
                continue
        out[col] = sum(vals) if col != "max_rss" else (max(vals) if vals else None)
    return out


def _add_benchmark(study: Study, path: Path) -> None:
    """File ``benchmarks/{rule}[/{wildcards}].tsv`` under its rule (jobs summed, RSS max)."""
    parts = path.with_suffix("").parts
    rule = parts[parts.index("benchmarks") + 1] if "benchmarks" in parts[:-1] else path.stem
    b = _read_benchmark(path)
    old = study.benchmarks.get(rule)
    if old:
        b = {
            "jobs": old["jobs"] + b["jobs"],
            "s": (old["s"] or 0) + (b["s"] or 0),
            "cpu_time": (old["cpu_time"] or 0) + (b["cpu_time"] or 0),
            "max_rss": max(old["max_rss"] or 0, b["max_rss"] or 0),
        }
    study.benchmarks[rule] = b


def _cubes_by_kind(paths: list[Path]) -> dict[str, Path]:
    """Study cubes filed by their ``study_kind`` attribute (written by
    :func:`ipmc.study.cube.assemble_cube`)."""
    found: dict[str, list[Path]] = {}
    for p in paths:
        if not p.exists():
            continue
        with open_netcdf(p) as ds:  # verified, attrs only
            kind = str(ds.attrs.get("study_kind", p.stem))
        found.setdefault(kind, []).append(p)
    return {k: next((p for p in v if p.stem == k), v[0]) for k, v in found.items()}


def _file_key(key: str, path: Path, content) -> str:
    """The key of a file: its input key, or ``{key}/{species}`` (``surrogates/{species}/
    {target}``) for the per-species files, the species read from the file itself."""
    if key == "reproduction" and path.suffix == ".nc":
        return "mode_shapes"
    if key not in PER_FILE_KEYS:
        return key
    if key == "surrogates":
        meta = content.get(META_KEY) or {}
        return (
            f"surrogates/{meta.get('species', path.parent.name)}/{content.get('target', path.stem)}"
        )
    if key in ("fidelity", "fidelity_sobol") and _is_fidelity_sobol(content):
        return f"fidelity_sobol/{content.attrs.get(FIDELITY_SPECIES_ATTR, path.stem)}"
    if key == "fidelity_points":  # the species' operating points, fidelity_points/{species}
        if not isinstance(content, xr.Dataset) or content.attrs.get("format") != (
            FIDELITY_POINTS_FORMAT
        ):
            raise ValueError(
                f"{path}: not a file of the fidelity stage's operating points (format "
                f"{FIDELITY_POINTS_FORMAT!r})"
            )
        return f"fidelity_points/{content.attrs.get(FIDELITY_SPECIES_ATTR, path.parent.name)}"
    if key == "fidelity":  # the cube (fidelity/{species}) or an audit (fidelity/{species}/{target})
        if isinstance(content, xr.Dataset):
            return f"fidelity/{content.attrs.get(FIDELITY_SPECIES_ATTR, path.stem)}"
        meta = content.get(META_KEY) or {}
        return (
            f"fidelity/{meta.get('species', path.parent.name)}/{content.get('target', path.stem)}"
        )
    if key == "uncertainty" and SPECIES in content.coords and content[SPECIES].ndim == 0:
        return f"uncertainty/{content[SPECIES].item()}"
    species_attr = sensitivity_format.POINT_ATTRS[SPECIES]
    if key in ("sensitivity", "sensitivity_maps") and species_attr in content.attrs:
        return f"{key}/{content.attrs[species_attr]}"
    return f"{key}/{path.stem.removesuffix('_maps')}"


def _is_fidelity_sobol(content) -> bool:
    """Whether ``content`` is a file of the UVLM-level Sobol job (a folder given as input
    ``fidelity`` holds them beside the cubes)."""
    return isinstance(content, xr.Dataset) and FIDELITY_SOBOL_MARK in content.data_vars


def load_study(
    inputs: Mapping[str, object], config: Mapping, report_dir: Path, provenance: Mapping
) -> Study:
    """Read every input file (keys :data:`INPUT_KEYS`) into a :class:`Study`."""
    study = Study(config=config, report_dir=Path(report_dir), provenance=dict(provenance))
    inputs = dict(inputs)
    unknown = sorted(set(inputs) - set(INPUT_KEYS))
    if unknown:
        raise ValueError(f"unknown report inputs {unknown}; allowed: {list(INPUT_KEYS)}")
    for kind, path in _cubes_by_kind(_as_list(inputs.pop("cubes", None))).items():
        inputs.setdefault(kind, path)
    for p in _as_list(inputs.pop("calibration", None)):  # per_species.json, joint.json
        inputs.setdefault(f"calibration_{p.stem}", p)
    for key, value in inputs.items():
        paths = _as_list(value)
        single = key not in (*PER_FILE_KEYS, "benchmarks", "reproduction")
        if single and len(paths) > 1:
            raise ValueError(f"input {key!r} takes one file, got {len(paths)}")
        for p in paths:
            if not p.exists():
                study.missing.append(str(p))
            elif key == "benchmarks":
                _add_benchmark(study, p)
            elif key == "surrogates" and p.suffix != ".json":
                continue  # the GP itself (.nc) and its designs are not shown; the audit is
            elif key == "fidelity" and p.suffix == ".nc" and p.parent.name != "fidelity":
                continue  # a species folder's design and surrogates (.nc); its audits are read
            elif key == "fidelity_points" and p.name != FIDELITY_POINTS_FILE:
                continue  # a species folder's other files (design, surrogates, audits)
            elif p.suffix == ".nc":
                ds = _open_nc(p)
                fkey = _file_key(key, p, ds)
                study.datasets[fkey], study.paths[fkey] = ds, p
            else:
                doc = read_json(p)
                fkey = _file_key(key, p, doc)
                study.documents[fkey], study.paths[fkey] = doc, p
    if BEAM_VALIDITY not in inputs:
        p = Path(__file__).resolve().parents[1] / _BEAM_VALIDITY_FILE
        if p.exists():
            study.documents[BEAM_VALIDITY], study.paths[BEAM_VALIDITY] = read_json(p), p
    return study


# --------------------------------------------------------------------------------------------
# selections
# --------------------------------------------------------------------------------------------


def species_of(ds: xr.Dataset | None) -> list[str]:
    """The species along the file's species dimension ([] without one)."""
    if ds is None or SPECIES not in ds.dims:
        return []
    return [str(s) for s in ds[SPECIES].values.tolist()]


def index_of(ds: xr.Dataset, dim: str, value) -> int | None:
    """Index along ``dim`` of ``value``: a label exactly, a number as the nearest coordinate
    value (``value`` in the unit of :data:`ipmc.study.experiments.CONDITIONS`, converted to the
    coordinate's ``units``); None when ``dim`` is not a dimension or the label is absent."""
    if dim not in ds.dims:
        return None
    c = ds[dim]
    if c.dtype.kind in "USO":
        labels = [str(v) for v in c.values.tolist()]
        return labels.index(str(value)) if str(value) in labels else None
    unit = CONDITIONS[dim][0] if dim in CONDITIONS else c.attrs.get("units")
    target = float(convert(value, unit, c.attrs.get("units", unit)))
    return int(np.nanargmin(np.abs(c.values.astype(float) - target)))


def select(ds: xr.Dataset, var: str | None = None, **wanted) -> dict[str, int]:
    """``{dim: index}`` of the ``wanted`` values (None: leave the dim free) along the dims of
    ``ds[var]`` (of ``ds`` without ``var``); dims absent from the file are skipped, and a label
    the file does not have selects its first one (which the operating-point label then names)."""
    dims = ds[var].dims if var else tuple(ds.dims)
    out = {}
    for dim, value in wanted.items():
        if value is None or dim not in dims:
            continue
        i = index_of(ds, dim, value)
        out[dim] = 0 if i is None else i
    return out


def seed_selection(
    ds: xr.Dataset,
    var: str | None = None,
    *,
    free: Sequence[str] = (),
    at: Mapping[str, object] | None = None,
) -> dict[str, int]:
    """:func:`select` at :data:`SEED_POINT`, with the dims ``free`` left free and the values
    ``at`` (dim -> value) replacing the seed's."""
    wanted = {**SEED_POINT, **(at or {})}
    return select(ds, var, **{d: v for d, v in wanted.items() if d not in free})


def coord_value(ds: xr.Dataset, dim: str, isel: Mapping[str, int]):
    """The coordinate value of ``dim`` at ``isel`` (in the file's unit), None if not selected."""
    if dim not in isel or dim not in ds.coords:
        return None
    v = ds[dim].values[isel[dim]]
    return v.item() if hasattr(v, "item") else v


def complete(ds: xr.Dataset, var: str, isel: Mapping[str, int]) -> dict[str, int]:
    """``isel`` restricted to the dims of ``ds[var]``, index 0 for every other dim of it."""
    out = {k: int(v) for k, v in isel.items() if k in ds[var].dims}
    out.update({d: 0 for d in ds[var].dims if d not in out})
    return out


def coord(ds: xr.Dataset, dim: str, to: str | None = None) -> np.ndarray:
    """The coordinate ``dim`` as floats, converted to ``to``."""
    c = ds[dim]
    return convert(c.values, c.attrs.get("units", ""), to) if to else c.values.astype(float)


def line(
    ds: xr.Dataset, var: str, fixed: Mapping[str, int], to: str | None, free: str | None = None
) -> np.ndarray:
    """``ds[var]`` along dim ``free`` at the indices ``fixed`` (index 0 for any other dim), in
    unit ``to``, with invalid points (:data:`ipmc.study.cube.VALID` false) as NaN."""
    da = ds[var]
    sel = {k: int(v) for k, v in fixed.items() if k in da.dims and k != free}
    sel.update({d: 0 for d in da.dims if d not in sel and d != free})
    da = da.isel(sel)
    if VALID in ds.data_vars and var != VALID:
        mask = ds[VALID].isel({k: v for k, v in sel.items() if k in ds[VALID].dims})
        da = da.where(mask.astype(bool))
    return convert(da.values, ds[var].attrs.get("units", ""), to)
