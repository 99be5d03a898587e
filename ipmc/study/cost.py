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
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from ipmc.study.config import ConfigError, study_spec
from ipmc.study.design import design_shape, n_chunks

__all__ = ["JOB_OVERHEAD_S", "POINT_COST_S", "CostEstimate", "check_cost", "estimate"]

POINT_COST_S: Mapping[tuple[str, str | None], tuple[float, float]] = {
    ("frequency_response", None): (2.4e-6, 0.0),
    ("operating_grid", "section75"): (12e-6, 44e-9),
    ("operating_grid", "strip"): (10e-6, 32e-9),
    ("material_sweeps", "section75"): (14e-6, 44e-9),
    ("material_sweeps", "strip"): (15e-6, 32e-9),
    ("monte_carlo", "section75"): (15e-6, 44e-9),
    ("monte_carlo", "strip"): (21e-6, 32e-9),
}
"""CPU seconds per design point, ``(a, b)``: ``a + b n_phase`` for ``section75``,
``a + b n_phase n_strips`` for ``strip``, ``a`` for the frequency response (``n_modes`` 6).

Measured with ``benchmarks/bench_point_cost.py`` (``time.process_time`` of
:func:`ipmc.study.cube.evaluate_chunk`, one BLAS thread, 2000-4000 points, best of 3) at
``n_phase, n_strips = 180, 20`` (the defaults) and ``64, 8``, three runs on the project's
2-core machine at load averages 3.7-7.5 (other engineers' jobs). ``b`` per method is the
median over the kinds and runs (44 ns per phase, 32 ns per phase-strip; single fits scatter
from 24 to 60 ns), ``a`` the median cost at the defaults minus ``b`` times the work
(defaults: section75 20-23 us, strip 125-136 us per point). An estimate to a factor of ~2,
which is all a cap needs; cross-check: the default operating grid's 10 chunk jobs took 44.5 s
of wall time in all (``results/benchmarks/solve_operating_grid``), the estimate is 34 s of
points plus 10 x :data:`JOB_OVERHEAD_S`. Monte-Carlo and sweep points cost more than the
grid's: each has its own structure (the operating point's peak search), a grid shares one per
species."""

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
    shape = design_shape(spec)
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
    if problems:
        raise ConfigError(problems)
    return estimates
