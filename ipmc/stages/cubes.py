"""Stages `structure`, `sweep` and `montecarlo`: solve a chunk of a study, merge its shards.

One chunk job evaluates a contiguous range of design points (:func:`ipmc.study.cube.evaluate_chunk`)
and writes its shard atomically; one merge job verifies every shard of the study (checksums and
content hash, :func:`ipmc.study.io.open_shards`) and streams them into its cube
(:func:`ipmc.study.cube.assemble_cube`), lazily and atomically.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

from threadpoolctl import threadpool_limits

from ipmc.study.cube import assemble_cube, evaluate_chunk
from ipmc.study.io import open_shards, write_netcdf
from ipmc.study.provenance import provenance

__all__ = ["merge_shards", "solve_chunk"]


def solve_chunk(
    spec: Mapping,
    chunk: int,
    output: str | os.PathLike,
    *,
    bounds: tuple[int, int] | None = None,
    delay: float = 0.0,
    threads: int = 1,
) -> Path:
    """Evaluate chunk ``chunk`` (points ``bounds``, see :func:`ipmc.study.cube.evaluate_chunk`)
    of study ``spec`` and write its shard to ``output`` (atomically, checksummed, sealed)."""
    with threadpool_limits(limits=threads):
        shard = evaluate_chunk(spec, int(chunk), bounds=bounds, delay=delay)
    return write_netcdf(shard, output)


def merge_shards(
    paths: Sequence[str | os.PathLike],
    spec: Mapping,
    output: str | os.PathLike,
    *,
    command: str | None = None,
) -> Path:
    """Merge a study's shards into its cube at ``output`` (lazily, atomically).

    Parameters
    ----------
    paths : sequence of path
        Every shard of the study (any order).
    spec : mapping
        The study specification (:func:`ipmc.study.config.study_spec`; its
        :func:`ipmc.study.config.result_spec` is enough).
    output : path
        The cube file, ``results/cubes/{study}.nc``.
    command : str, optional
        The command that ran the workflow, recorded in ``history``.
    """
    shards, counts = open_shards(paths, spec)
    try:
        cube = assemble_cube(shards, spec, provenance(command), counts)
        return write_netcdf(cube, output)
    finally:
        shards.close()
