"""What a study costs before it runs: design points, chunk jobs, CPU time and disk.

:func:`estimate` reads only the study specification (cheap: no design is built), so the
Snakefile can refuse a runaway study (:func:`check_cost`) before Snakemake builds the DAG:
a 1000 x 1000 x 1000 operating grid is 3e9 points per species and method, hundreds of jobs,
days of CPU and terabytes, and nothing in the schema alone stops it. The caps are the config's
``execution.max_points`` and ``execution.max_core_hours`` (per study; ``execution`` is not
part of the cubes' ``config_sha256``).

The CPU time is ``points x seconds per point + jobs x JOB_OVERHEAD_S``, with the seconds per
point of :data:`POINT_COST_S` (measured by ``benchmarks/bench_point_cost.py``). The disk is
what the shards and the cube hold uncompressed (float64 outputs, int8 reason and efficiency
status, bool mask); zlib level 1 writes about a third of it for the default studies.

The UVLM tier is capped the same way (:func:`uvlm_estimates`): the fidelity stage runs
``species x (n_train + n_test)`` UVLM points, the design stage rechecks its picks by the
UVLM and its multi-fidelity search runs ``n_initial + n_holdout + rounds x batch_size`` (each
stage capped on its own), each run costing :func:`uvlm_run_seconds` (panels, steps and the
growing wake: :data:`UVLM_COST_S`) and each job :data:`UVLM_JOB_START_S`; a stage above
``execution.max_core_hours`` is refused with its runs, their cost and the parameters to shrink.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from ipmc.study.config import ConfigError, study_spec
from ipmc.study.config.design_search import mf_blocks
from ipmc.study.experiments import experiment_shape, n_chunks
from ipmc.study.formats.design_search import PICKS

__all__ = [
    "DESIGN_UVLM_RUNS",
    "JOB_OVERHEAD_S",
    "POINT_COST_S",
    "UVLM_COST_S",
    "UVLM_JOB_START_S",
    "CostEstimate",
    "UVLMCost",
    "check_cost",
    "estimate",
    "uvlm_estimates",
    "uvlm_run_seconds",
]

POINT_COST_S: Mapping[tuple[str, str | None], tuple[float, float]] = {
    ("frequency_response", None): (3.6e-6, 0.0),
    ("operating_grid", "section75"): (18e-6, 44e-9),
    ("operating_grid", "strip"): (76e-6, 32e-9),
    ("material_sweeps", "section75"): (22e-6, 44e-9),
    ("material_sweeps", "strip"): (26e-6, 32e-9),
    ("monte_carlo", "section75"): (67e-6, 44e-9),
    ("monte_carlo", "strip"): (27e-6, 32e-9),
}
"""CPU seconds per design point, ``(a, b)``: ``a + b n_phase`` for ``section75``,
``a + b n_phase n_strips`` for ``strip``, ``a`` for the frequency response (``n_modes`` 6).

Measured with ``benchmarks/bench_point_cost.py --points 2000 --repeat 2`` (``time.process_time``
of :func:`ipmc.study.cube.evaluate_chunk`, one BLAS thread, best of 2) with the motion in air
(``model.coupling: aeroelastic``, the default), on the project's 2-core machine at a load
average of 14.6 (other engineers' jobs), at ``n_phase, n_strips = 180, 20`` (the defaults) and
``64, 8``. Under that load the fitted slopes scatter (section75 -27 to 80 ns per phase), so
``b`` stays the median of the earlier in-vacuo runs (44 ns per phase, 32 ns per phase-strip:
the coupled solve runs on its own phases, ``model.balance``, independent of ``n_phase``) and
``a`` is the cost at the defaults minus ``b`` times the work (defaults: section75 25-75 us,
strip 141-191 us per point). The coupled balance is the part that grew: the Monte-Carlo points
(each its own structure and material) separate more often than the grid's. An estimate to a
factor of ~2, which is all a cap needs. Monte-Carlo and sweep points cost more than the grid's
in section75: each has its own structure (the operating point's peak search), a grid shares one
per species."""

JOB_OVERHEAD_S = 2.0
"""CPU seconds a chunk or merge job costs besides its points: Snakemake's job start and the
imports of the job's Python (numpy, xarray, netCDF4), ~1-2 s each (``results/benchmarks/``
of the default study: the smallest chunk jobs take ~1.1 s of wall time)."""

_BYTES = {"float64": 8, "int8": 1, "bool": 1}


@dataclass(frozen=True)
class CostEstimate:
    """The estimated cost of one study (:func:`estimate`)."""

    kind: str
    """The study's kind."""
    shape: Mapping[str, int]
    """Design dimension -> length."""
    points: int
    """Design points."""
    jobs: int
    """Chunk jobs (plus one merge job, not counted here)."""
    seconds_per_point: float
    """Mean CPU seconds per point over the study's methods [s]."""
    core_hours: float
    """CPU time of the chunk and merge jobs [h of one core]."""

    @property
    def disk_bytes(self) -> int:
        """Shards plus cube, uncompressed [bytes]."""
        return self.points * _bytes_per_point(self.kind)

    def describe(self) -> str:
        """``6e+09 design points (species 3 x ...) in 600 chunk jobs: ~... core-hours ...``."""
        dims = " x ".join(f"{name} {size}" for name, size in self.shape.items())
        return (
            f"{self.points:.3g} design points ({dims}) in {self.jobs} chunk "
            f"job{'s' if self.jobs != 1 else ''}: about "
            f"{self.core_hours:.3g} core-hours ({self.seconds_per_point * 1e6:.3g} us per "
            f"point) and {_size(self.disk_bytes)} of shards and cube (uncompressed)"
        )


def _size(n: float) -> str:
    for unit in ("bytes", "kB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000
    raise AssertionError("unreachable")  # pragma: no cover


def _seconds_per_point(spec: Mapping) -> float:
    kind, model = spec["kind"], spec["model"]
    if kind == "frequency_response":
        return POINT_COST_S[kind, None][0]
    costs = []
    for method in spec["method"]:
        a, b = POINT_COST_S[kind, method]
        work = model["n_phase"] * (model["n_strips"] if method == "strip" else 1)
        costs.append(a + b * work)
    return sum(costs) / len(costs)  # every method has the same number of points


def _bytes_per_point(kind: str) -> int:
    # imported here: ipmc.study.cube pulls in the physics and scipy.special (~0.25 s), and
    # check_cost runs at every parse of the Snakefile (every job's too); the output registry
    # is needed only to describe a refused study
    from ipmc.study.cube import FREQUENCY_OUTPUTS, PERFORMANCE_OUTPUTS

    outputs = FREQUENCY_OUTPUTS if kind == "frequency_response" else PERFORMANCE_OUTPUTS
    data = len(outputs) * _BYTES["float64"] + _BYTES["int8"]  # outputs and invalid_reason
    if "efficiency" in outputs:
        data += _BYTES["int8"]  # efficiency_status: why the efficiency is undefined
    # a shard also stores its `point` index (int64); the cube adds the `valid` mask
    return (data + _BYTES["float64"]) + (data + _BYTES["bool"])


def estimate(spec: Mapping) -> CostEstimate:
    """The cost of study ``spec`` (:func:`ipmc.study.config.study_spec`), before it runs."""
    shape = experiment_shape(spec)
    points = math.prod(shape.values())
    jobs = n_chunks(spec)
    per_point = _seconds_per_point(spec)
    seconds = points * per_point + (jobs + 1) * JOB_OVERHEAD_S
    return CostEstimate(
        kind=spec["kind"],
        shape=shape,
        points=points,
        jobs=jobs,
        seconds_per_point=per_point,
        core_hours=seconds / 3600.0,
    )


def check_cost(config: Mapping) -> dict[str, CostEstimate]:
    """Estimate every study of a checked config; refuse those above the caps (ConfigError).

    Returns study name -> :class:`CostEstimate`. The caps are ``execution.max_points`` and
    ``execution.max_core_hours``; the message gives the estimate and how to raise a cap.
    """
    execution = config["execution"]
    max_points, max_hours = execution["max_points"], execution["max_core_hours"]
    estimates, problems = {}, []
    for name in config["studies"]:
        cost = estimates[name] = estimate(study_spec(config, name))
        over = []
        if cost.points > max_points:
            over.append(f"execution.max_points = {max_points} points")
        if cost.core_hours > max_hours:
            over.append(f"execution.max_core_hours = {max_hours:g}")
        if over:
            raise_to = f"max_points: {cost.points}, " * (cost.points > max_points)
            raise_to += f"max_core_hours: {math.ceil(cost.core_hours)}" * (
                cost.core_hours > max_hours
            )
            problems.append(
                f"studies.{name}: {cost.describe()}; allowed: at most {' and '.join(over)} "
                f"per study - shrink its axes (or n_samples), or raise the cap if the machine "
                f"can take it: `execution: {{{raise_to.rstrip(', ')}}}` in the config file"
            )
    problems += _design_problems(config, max_points, max_hours)
    problems += _uvlm_problems(config, max_hours)
    if problems:
        raise ConfigError(problems)
    return estimates


def _design_problems(config: Mapping, max_points: int, max_hours: float) -> list[str]:
    """The design search's sample against the same caps (its points cost at most a Monte-Carlo
    point each: a nested sample solves each geometry's structure once, 1.4-3.2x cheaper)."""
    design = config.get("design")
    if not isinstance(design, Mapping) or not design.get("enabled", True):
        return []
    sample = design["sample"]
    points = sample["n_geometries"] * sample["n_conditions"]
    a, b = POINT_COST_S["monte_carlo", design["method"]]
    model = config["model"]
    work = model["n_phase"] * (model["n_strips"] if design["method"] == "strip" else 1)
    hours = points * (a + b * work) / 3600.0
    over = [f"execution.max_points = {max_points} points"] * (points > max_points)
    over += [f"execution.max_core_hours = {max_hours:g}"] * (hours > max_hours)
    if not over:
        return []
    return [
        f"design.sample: {points} design points (n_geometries x n_conditions), about "
        f"{hours:.3g} core-hours; allowed: at most {' and '.join(over)} - shrink the sample, "
        "or raise the cap in `execution`"
    ]


# --------------------------------------------------------------------------------------------
# The UVLM tier: the fidelity stage's runs and the design stage's recheck

UVLM_COST_S = (8.3e-3, 3.0e-3, 2.1e-4, 2.0e-7, 1.7e-7)
"""CPU seconds of one PteraSoftware run, ``(r, s, p, q, w)``: ``r + n (s + p P + q P^2) +
w P W`` with ``n`` the time steps, ``P = 2 n_chordwise n_spanwise`` the bound panels of the
pair and ``W = n_spanwise n (n - 1)`` the wake panels summed over the steps (each step sheds a
row of ``n_spanwise`` panels per wing and the whole wake is kept), :func:`uvlm_run_seconds`.

``s + p P`` is the per-step work of the library's Python objects (geometry, movement, loads
of each panel), ``q P^2`` the bound panels' mutual influence and ``w P W`` the wake's
influence on them: the part of the solver's step that grows with the wake
(``benchmarks/bench_uvlm.py --part split``); ``q`` and ``w`` come out alike, the same vortex
kernel. Measured with ``benchmarks/bench_uvlm_cost.py --repeat 1`` (``time.process_time`` of
:func:`ipmc.physics.uvlm.uvlm_performance`, one thread, warm numba cache, one cycle, no time
extrapolation) on 13 discretisations, 2 x 2 panels per wing with 8 to 256 steps up to
32 x 32 panels with 8 steps (0.05-12 s each), least squares on relative errors, on the
project's 2-core machine at load average 4.8-5.3 (other engineers' jobs); each run within
12 % of the rounded constants. A first calibration at load 3 without the ``q`` term fitted
``r, s, p, w = 0.012, 2.4e-3, 2.6e-4, 1.6e-7``; at load 11 every run took ~1.5x longer: an
estimate to a factor of ~2, all a cap needs. At the
defaults (3 x 8 panels, 32 x 2 steps, extrapolated from a second run at 16 x 2) a run costs
1.6 s, inside the 1.5-3.4 s per point measured for ``fidelity.points_per_job``.
Cross-check: the default study's 24 UVLM jobs (192 points) took about a third of its 1750 CPU s
(docs/model.md sec. 6.8, idle machine), ~580 s; the estimate is
192 x 1.6 + 24 x :data:`UVLM_JOB_START_S` = 390 s, low by ~1.5x (a point's other work: its
operating point, the record, the log)."""

UVLM_JOB_START_S = 3.0
"""CPU seconds a UVLM job costs besides its runs: Snakemake's job start, the imports of the
job's Python and PteraSoftware's (with pyvista, vtk and numba, ~2 s: ``ipmc.physics.
uvlm_lattice``) and the load of numba's JIT cache (config ``fidelity.points_per_job``)."""

DESIGN_UVLM_RUNS = len(PICKS)
"""UVLM runs of the design stage's recheck: one job per pick of the self-propelled front
(:data:`ipmc.study.formats.design_search.PICKS`)."""


def uvlm_run_seconds(
    n_chordwise: int,
    n_spanwise: int,
    steps_per_cycle: int,
    n_cycles: int,
    time_extrapolation: bool,
) -> float:
    """CPU seconds of one :func:`ipmc.physics.uvlm.uvlm_performance` call (:data:`UVLM_COST_S`;
    with ``time_extrapolation`` a second run at half the steps per cycle)."""
    r, s, p, q, w = UVLM_COST_S
    panels = 2 * n_chordwise * n_spanwise

    def one(steps: int) -> float:
        per_step = s + p * panels + q * panels * panels
        return r + steps * per_step + w * panels * n_spanwise * steps * (steps - 1)

    seconds = one(steps_per_cycle * n_cycles)
    if time_extrapolation:
        seconds += one(steps_per_cycle // 2 * n_cycles)
    return seconds


@dataclass(frozen=True)
class UVLMCost:
    """The estimated cost of a stage's UVLM runs (:func:`uvlm_estimates`)."""

    section: str
    """The config section whose runs these are (``fidelity``, ``design.uvlm``)."""
    counts: str
    """How the runs are counted (``species 3 x (n_train 48 + n_test 16)``)."""
    settings: Mapping
    """The discretisation (``n_chordwise``, ``n_spanwise``, ``steps_per_cycle``,
    ``n_cycles``, ``time_extrapolation``)."""
    runs: int
    """UVLM runs."""
    jobs: int
    """UVLM jobs (each pays :data:`UVLM_JOB_START_S`)."""
    other_jobs: int
    """The stage's other jobs (design, merge, fits: :data:`JOB_OVERHEAD_S` each)."""

    @property
    def seconds_per_run(self) -> float:
        """CPU seconds of one run (:func:`uvlm_run_seconds`) [s]."""
        return uvlm_run_seconds(**self.settings)

    @property
    def core_hours(self) -> float:
        """CPU time of the runs and the jobs [h of one core]."""
        seconds = self.runs * self.seconds_per_run + self.jobs * UVLM_JOB_START_S
        return (seconds + self.other_jobs * JOB_OVERHEAD_S) / 3600.0

    def describe(self) -> str:
        """``192 UVLM runs of about 2.1 s each (species 3 x ...; 3 x 8 panels ...) ...``."""
        u = self.settings
        extrapolation = ", time extrapolation" * bool(u["time_extrapolation"])
        return (
            f"{self.runs} UVLM runs of about {self.seconds_per_run:.3g} s each ({self.counts}; "
            f"{self.section}.uvlm: {u['n_chordwise']} x {u['n_spanwise']} panels per wing, "
            f"{u['steps_per_cycle']} steps per cycle x {u['n_cycles']} "
            f"cycle{'s' if u['n_cycles'] != 1 else ''}{extrapolation}) "
            f"in {self.jobs} job{'s' if self.jobs != 1 else ''}: about "
            f"{self.core_hours:.3g} core-hours"
        )


def _uvlm_settings(section: Mapping, time_extrapolation: bool) -> dict:
    u = section["uvlm"]
    names = ("n_chordwise", "n_spanwise", "steps_per_cycle", "n_cycles")
    return {
        **{k: int(u[k]) for k in names},
        "time_extrapolation": bool(u.get("time_extrapolation", time_extrapolation)),
    }


def uvlm_estimates(config: Mapping) -> dict[str, UVLMCost]:
    """The UVLM runs of a checked config: ``fidelity`` (species x (n_train + n_test) runs in
    blocks of ``points_per_job``, and the species' operating points, voltage x speed runs in one
    job per species) and ``design`` (the recheck of :data:`DESIGN_UVLM_RUNS`
    picks, one job each, with ``ipmc.physics.uvlm``'s time extrapolation); enabled ones only."""
    out = {}
    fidelity = config.get("fidelity")
    if isinstance(fidelity, Mapping) and fidelity.get("enabled", True):
        species = fidelity["species"] or config["studies"][fidelity["study"]]["species"]
        n_train, n_test = fidelity["design"]["n_train"], fidelity["design"]["n_test"]
        blocks = -(-(n_train + n_test) // fidelity["points_per_job"])
        sobol = bool(fidelity["sobol"]["enabled"])
        # the species' own operating points: voltage x speed runs in one job per species
        points = fidelity.get("operating_points") or {}
        n_points = len(points["voltage"]) * len(points["speed"]) if points.get("enabled") else 0
        extra = f" + operating_points {n_points}" * bool(n_points)
        out["fidelity"] = UVLMCost(
            section="fidelity",
            counts=f"species {len(species)} x (n_train {n_train} + n_test {n_test}{extra})",
            settings=_uvlm_settings(fidelity, True),
            runs=len(species) * (n_train + n_test + n_points),
            jobs=len(species) * (blocks + bool(n_points)),
            # per species: the design, the merge, a fit per target, the Sobol indices
            other_jobs=len(species) * (2 + len(fidelity["targets"]) + sobol),
        )
    design = config.get("design")
    if (
        isinstance(design, Mapping)
        and design.get("enabled", True)
        and design["uvlm"].get("enabled", True)
    ):
        out["design"] = UVLMCost(
            section="design",
            counts=f"{DESIGN_UVLM_RUNS} picks of the self-propelled front",
            # the recheck calls ipmc.physics.uvlm with its default time extrapolation (on)
            settings=_uvlm_settings(design, True),
            runs=DESIGN_UVLM_RUNS,
            jobs=DESIGN_UVLM_RUNS,
            other_jobs=1,  # the merge
        )
    if isinstance(design, Mapping) and design.get("enabled", True):
        mf = design.get("mf")
        if isinstance(mf, Mapping) and mf.get("enabled", True):
            out["design.mf"] = _mf_cost(mf)
    return out


def _mf_cost(mf: Mapping) -> UVLMCost:
    """The multi-fidelity search's UVLM runs: the initial and held-out runs (round 0), then one
    batch per round, in jobs of ``points_per_job`` runs (:func:`ipmc.study.config.design_search.
    mf_blocks`); besides them the points job, one acquisition job per round, the audit and the
    verified front."""
    rounds = int(mf["rounds"])
    spec = {"mf": mf}
    return UVLMCost(
        section="design.mf",
        counts=(
            f"n_initial {mf['n_initial']} + n_holdout {mf['n_holdout']} + rounds {rounds} x "
            f"batch_size {mf['batch_size']}"
        ),
        settings=_uvlm_settings(mf, True),
        runs=int(mf["n_initial"]) + int(mf["n_holdout"]) + rounds * int(mf["batch_size"]),
        jobs=sum(mf_blocks(spec, r) for r in range(rounds + 1)),
        other_jobs=3 + rounds,
    )


_UVLM_SHRINK = {
    "fidelity": "shrink fidelity.design.n_train / n_test, the species or fidelity.uvlm",
    "design": "coarsen design.uvlm (or disable it: design.uvlm.enabled: false)",
    "design.mf": "shrink design.mf.n_initial / n_holdout / rounds / batch_size or coarsen "
    "design.mf.uvlm (or disable it: design.mf.enabled: false)",
}


def _uvlm_problems(config: Mapping, max_hours: float) -> list[str]:
    """The UVLM runs of the fidelity stage and the design recheck against the CPU-time cap."""
    problems = []
    for name, cost in uvlm_estimates(config).items():
        if cost.core_hours > max_hours:
            problems.append(
                f"{name}: {cost.describe()}; allowed: at most execution.max_core_hours = "
                f"{max_hours:g} per stage - {_UVLM_SHRINK[name]}, or raise the cap if the "
                f"machine can take it: `execution: {{max_core_hours: "
                f"{math.ceil(cost.core_hours)}}}` in the config file"
            )
    return problems
