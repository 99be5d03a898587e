"""A Monte-Carlo cube several times larger than the memory of the process is merged and reduced.

The merge rule's library call (:func:`ipmc.stages.cubes.merge_shards`) and the uncertainty
rule's reader and reduction (:func:`ipmc.study.io.open_cube`,
:func:`ipmc.analysis.uncertainty.summarize`: mean, std and quantiles over ``sample``) run in a
subprocess whose address space is capped with ``resource.setrlimit(RLIMIT_AS)`` at
:data:`LIMIT` bytes; the cube's size in memory is several times what the capped process has left
once its modules are imported (asserted on the VmSize the child measures after its imports).
They succeed only because every step is lazy (dask chunks, netCDF read and written chunk by
chunk); the control test shows that the eager path (load the cube) dies under the same cap, so
the cap really binds.

The shards are synthetic, in the exact format of ``ipmc.study.cube.evaluate_chunk`` (same variables,
attrs and ``config_sha256``), for a real Monte-Carlo study specification built from
config/test.yaml: solving 17 million points would take hours, and the merge and the reduction
do not care where the numbers come from. Their values are chosen so that (i) every statistic
checked below has a closed form and (ii) zlib compresses them well, so that the test writes
about 80 MB to disk while the cube holds :data:`CUBE_BYTES` bytes in memory.

Measured (2 cores, load about 5, commit a253a5e), printed by
``PYTHONPATH=$PWD .venv/bin/python -m pytest -n 0 -s -p no:cacheprovider
tests/workflow/test_large_cube.py``: "cube 1.66 GiB in memory (41 MiB on disk), cap 768 MiB,
VmSize after imports 307 MiB, VmPeak merge 504 MiB, whole 584 MiB, 46.0 s" (cube 3.7 times the
461 MiB left after the imports; 184 MiB of margin under the cap), shards written in 8.6 s, the
eager control 2.9 s. With 2^19 samples the same test took 86 s (VmPeak 700 MiB) plus 16 s for
the shards.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr

from ipmc.study.config import check_config, result_spec, sha256_of, study_spec
from ipmc.study.cube import PERFORMANCE_OUTPUTS, REASONS, _reason_attrs
from ipmc.study.experiments import chunk_bounds, n_chunks, n_points
from ipmc.study.io import seal_netcdf, write_netcdf
from tests.fixtures.tiny_config import tiny_config

REPO = Path(__file__).resolve().parents[2]

LIMIT = 768 * 2**20
"""Address-space cap of the subprocess [bytes]: 768 MiB. Importing numpy, scipy, xarray, dask,
netCDF4 and ipmc alone takes 300-350 MiB of it (VmSize); the lazy merge peaks at about 500 MiB,
the reduction at about 580 MiB (module docstring): the margin of about 180 MiB absorbs other
library versions and allocators, and the cube stays over 3 times what is left after the
imports."""

N_SAMPLES = 2**18  # [1] Monte-Carlo samples
VOLTAGES = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0]  # [V]
SPEEDS = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]  # [m/s]
N_OPS = len(VOLTAGES) * len(SPEEDS)  # operating points per sample (one pitch)
CHUNK_SIZE = 2**21  # [points/shard]: 8 shards of 220 MB each in memory
LEVELS = 1024  # distinct sample values per operating point (see _values)
REDUCED = ("lift", "thrust", "net_lift_pair")  # outputs whose statistics are taken

# 10 float64 outputs + int8 invalid_reason per point in a shard, + bool `valid` in the cube
CUBE_BYTES = N_SAMPLES * N_OPS * (8 * len(PERFORMANCE_OUTPUTS) + 1 + 1)

# Runs in the capped subprocess: argv = limit, mode, work dir, variables to reduce.
CHILD = textwrap.dedent(
    """
    import json, resource, sys
    from pathlib import Path

    limit, mode, work = int(sys.argv[1]), sys.argv[2], Path(sys.argv[3])
    variables = sys.argv[4].split(",")
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    import xarray as xr

    from ipmc.stages.cubes import merge_shards
    from ipmc.study.io import open_cube, write_netcdf
    from ipmc.analysis.uncertainty import summarize

    def vm(key):  # [kB] of /proc/self/status
        return int(next(l for l in open("/proc/self/status") if l.startswith(key)).split()[1])

    report = {"imports": vm("VmSize")}
    spec = json.loads((work / "spec.json").read_text())
    shards = sorted(str(p) for p in (work / "shards").glob("*.nc"))
    cube_path = work / "cube.nc"
    species = spec["species"][0]
    if mode == "lazy":
        # what workflow/scripts/merge_cube.py does, then the reader and the quantile part of
        # workflow/scripts/uncertainty_summary.py (its convergence part is not bounded yet)
        merge_shards(shards, spec, cube_path, command="test_large_cube")
        report["merge_peak"] = vm("VmPeak")
        cube = open_cube(cube_path).sel(species=species)
        write_netcdf(summarize(cube, variables=variables), work / "summary.nc")
    elif mode == "eager":
        # the same reduction on a cube loaded whole; out of address space, numpy raises
        # MemoryError and HDF5's own failed allocation reaches netCDF4 as RuntimeError
        # ("NetCDF: HDF error"), depending on which allocation meets the cap first
        try:
            cube = xr.open_dataset(cube_path, engine="netcdf4").load().sel(species=species)
            summarize(cube, variables=variables)
        except (MemoryError, RuntimeError) as exc:
            report["failed"] = f"{type(exc).__name__}: {exc}"
            report["peak"] = vm("VmPeak")
            print(json.dumps(report))
            sys.exit(3)
    report["peak"] = vm("VmPeak")
    print(json.dumps(report))
    """
)

# Environment of the capped subprocess, as for a memory-capped batch job: one BLAS thread and two
# malloc arenas (idle thread pools and per-thread arenas would eat address space), and dask
# chunks of 32 MiB instead of 128 MiB (the quantiles rechunk to all samples of a block of
# operating points; a few such chunks are in memory at once).
CHILD_ENV = {
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MALLOC_ARENA_MAX": "2",
    "DASK_ARRAY__CHUNK_SIZE": "32MiB",
}


def _spec() -> dict:
    """The Monte-Carlo specification of config/test.yaml, scaled up (checked like a config)."""
    config = tiny_config()
    study = config["studies"]["monte_carlo"]
    study.update(
        n_samples=N_SAMPLES,
        voltage={"values": VOLTAGES},
        speed={"values": SPEEDS},
        chunk_size=CHUNK_SIZE,
    )
    config["studies"] = {"monte_carlo": study}
    check_config(config, REPO / "workflow" / "schemas" / "config.schema.yaml")
    return study_spec(config, "monte_carlo")


def _values(points: np.ndarray, k: int) -> np.ndarray:
    """Output ``k`` at flat points ``points``: ``k + op + (sample mod LEVELS) / LEVELS``.

    Points are in C order of (species, method, sample, voltage, pitch, speed) with one species,
    method and pitch, so ``sample = point // N_OPS`` and ``op = point % N_OPS``. The fractions
    are exact in binary, so the quantiles below are exact too.
    """
    sample, op = np.divmod(points, N_OPS)
    return k + op + (sample % LEVELS) / LEVELS


def _write_shards(spec: dict, folder: Path) -> None:
    """The study's shards, in the format of ipmc.study.cube.evaluate_chunk.

    CHUNK_SIZE is a multiple of LEVELS * N_OPS, so every shard holds the same values: shard 0 is
    written with ipmc.study.io.write_netcdf, the others are copies of it with their own ``point``
    coordinate and attrs, sealed again (a few seconds instead of a minute of compression).
    """
    assert CHUNK_SIZE % (LEVELS * N_OPS) == 0
    folder.mkdir()
    first = folder / "0.nc"
    for chunk in range(n_chunks(spec)):
        start, stop = chunk_bounds(spec, chunk)
        assert stop - start == CHUNK_SIZE
        points = np.arange(start, stop)
        attrs = {
            "study": spec["name"],
            "config_sha256": sha256_of(result_spec(spec)),
            "chunk": chunk,
            "point_start": start,
            "point_stop": stop,
            # every point valid: a zero count per invalid reason of the cube's codes
            **{f"n_invalid_{name}": 0 for code, name in REASONS.items() if code},
        }
        if chunk == 0:
            data_vars = {
                name: xr.Variable(("point",), _values(points, k), {"units": u, "long_name": ln})
                for k, (name, (u, ln)) in enumerate(PERFORMANCE_OUTPUTS.items())
            }
            data_vars["invalid_reason"] = xr.Variable(
                ("point",), np.zeros(points.size, np.int8), _reason_attrs()
            )
            shard = xr.Dataset(data_vars, coords={"point": points}, attrs=attrs)
            write_netcdf(shard, first)
            continue
        path = folder / f"{chunk}.nc"
        shutil.copyfile(first, path)
        with netCDF4.Dataset(path, "r+") as nc:
            nc["point"][:] = points
            nc.setncatts(attrs)
        seal_netcdf(path)  # edited in place: its content hash anew


def _run_capped(mode: str, work: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", CHILD, str(LIMIT), mode, str(work), ",".join(REDUCED)],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, **CHILD_ENV},
        cwd=work,
    )


@pytest.fixture(scope="module")
def large_study(tmp_path_factory):
    """A work folder with spec.json and the shards of a cube of CUBE_BYTES bytes."""
    work = tmp_path_factory.mktemp("large_cube")
    spec = _spec()
    assert n_points(spec) == N_SAMPLES * N_OPS
    (work / "spec.json").write_text(json.dumps(spec))
    t0 = time.perf_counter()
    _write_shards(spec, work / "shards")
    print(f"shards written in {time.perf_counter() - t0:.1f} s")
    return work


def _disk_bytes(paths) -> int:
    return sum(Path(p).stat().st_size for p in paths)


@pytest.mark.slow
def test_merge_and_reduce_a_cube_larger_than_memory(large_study):
    t0 = time.perf_counter()
    proc = _run_capped("lazy", large_study)
    elapsed = time.perf_counter() - t0
    assert proc.returncode == 0, f"lazy merge + reduction failed under the cap:\n{proc.stderr}"
    vm = {k: v * 1024 for k, v in json.loads(proc.stdout.strip().splitlines()[-1]).items()}
    print(
        f"cube {CUBE_BYTES / 2**30:.2f} GiB in memory "
        f"({_disk_bytes([large_study / 'cube.nc']) / 2**20:.0f} MiB on disk), "
        f"cap {LIMIT / 2**20:.0f} MiB, VmSize after imports {vm['imports'] / 2**20:.0f} MiB, "
        f"VmPeak merge {vm['merge_peak'] / 2**20:.0f} MiB, "
        f"whole {vm['peak'] / 2**20:.0f} MiB, {elapsed:.1f} s"
    )
    # what the capped process can hold once its modules are imported, measured in the child
    headroom = LIMIT - vm["imports"]
    assert CUBE_BYTES > 3 * headroom, (
        f"the cube ({CUBE_BYTES} B) must be several times the {headroom} B left under the cap"
    )

    with xr.open_dataset(large_study / "cube.nc", engine="netcdf4") as cube:
        assert dict(cube.sizes) == {
            "species": 1,
            "aero_method": 1,
            "sample": N_SAMPLES,
            "voltage": len(VOLTAGES),
            "pitch": 1,
            "speed": len(SPEEDS),
        }
        # spot check of the merge: the first and last sample of the first and last shard
        lift = cube["lift"].isel(species=0, aero_method=0, pitch=0)
        k = list(PERFORMANCE_OUTPUTS).index("lift")
        for s in (0, N_SAMPLES - 1):
            expected = _values(s * N_OPS + np.arange(N_OPS), k).reshape(len(VOLTAGES), -1)
            np.testing.assert_array_equal(lift.isel(sample=s).values, expected)

    # closed forms: for op point j, output k takes k + j + i/LEVELS, i = 0..LEVELS-1, each
    # N_SAMPLES/LEVELS times; np.quantile of that sample is the reference (linear method)
    levels = (np.arange(N_SAMPLES) % LEVELS) / LEVELS
    op = np.arange(N_OPS).reshape(len(VOLTAGES), len(SPEEDS))
    with xr.open_dataset(large_study / "summary.nc", engine="netcdf4") as summary:
        for name in REDUCED:
            k = list(PERFORMANCE_OUTPUTS).index(name)
            got = summary[name].isel(aero_method=0, pitch=0)
            for stat, value in [
                ("mean", levels.mean()),
                ("std", levels.std(ddof=1)),
                ("q05", np.quantile(levels, 0.05)),
                ("q50", np.quantile(levels, 0.5)),
                ("q95", np.quantile(levels, 0.95)),
            ]:
                offset = 0.0 if stat == "std" else k + op
                np.testing.assert_allclose(
                    got.sel(statistic=stat).values, offset + value, rtol=1e-12, atol=1e-12
                )
            assert (summary[f"{name}_n_valid"] == N_SAMPLES).all()


@pytest.mark.slow
def test_eager_load_fails_under_the_same_cap(large_study):
    """Control: loading the cube whole needs more than the cap (so the cap is binding)."""
    if not (large_study / "cube.nc").exists():
        pytest.skip("needs the cube of test_merge_and_reduce_a_cube_larger_than_memory")
    proc = _run_capped("eager", large_study)
    assert proc.returncode != 0, "the eager path fit under the cap: the cap proves nothing"
    assert proc.returncode == 3, proc.stderr  # failed on an allocation, not on anything else
    report = json.loads(proc.stdout.splitlines()[-1])
    # ... because the address space was used up: when an allocation fails the process holds
    # at least the cap minus the largest single request (one float64 variable of the cube;
    # HDF5's chunk buffers are smaller); an error unrelated to memory would fail far below
    variable_bytes = N_SAMPLES * N_OPS * 8
    assert report["peak"] * 1024 >= LIMIT - variable_bytes, report
