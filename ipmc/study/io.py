"""Disk access of the study layer: netCDF shards and cubes, and provenance.

The only :mod:`ipmc` module that touches disk. Writes are atomic (a temporary name in the target
directory, renamed when complete), so an interrupted job never leaves a truncated file under the
final name. Cubes are opened and merged lazily with dask: the merge of a study's shards streams
them into the cube chunk by chunk, without loading it whole.
"""

from __future__ import annotations

import datetime as _dt
import importlib.metadata
import json
import os
import platform
import subprocess
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path

import xarray as xr

import ipmc
from ipmc.study.config import sha256_of

__all__ = [
    "PROVENANCE_PACKAGES",
    "TIMESTAMP_ATTRS",
    "git_commit",
    "open_cube",
    "open_shards",
    "package_versions",
    "provenance",
    "write_netcdf",
]

PROVENANCE_PACKAGES = (
    "numpy",
    "scipy",
    "xarray",
    "netCDF4",
    "dask",
    "snakemake",
    "scikit-learn",
    "SALib",
    "matplotlib",
    "jinja2",
    "pyyaml",
)
"""Packages whose versions every output records (with Python and ipmc): cubes, analysis files,
stored surrogates and the report's provenance section. The one list of the package."""

TIMESTAMP_ATTRS = ("history", "date_created")
"""Global attrs that carry the time of the run (the only ones that differ between reruns)."""

_COMPRESSION = {"zlib": True, "complevel": 1, "shuffle": True}

CHUNK_CACHE_BYTES = 4 * 2**20
"""HDF5 chunk cache per open variable [bytes]. netCDF4's default, 64 MiB per variable and per
file, would keep a decompressed chunk of every variable of every open shard (a merge holds them
all open): the whole cube. Dask reads and writes whole chunks once, so no cache is needed."""


def _small_chunk_cache() -> None:
    """Applies to the files opened after the call."""
    import netCDF4

    netCDF4.set_chunk_cache(size=CHUNK_CACHE_BYTES)


def _encoding(ds: xr.Dataset) -> dict:
    """Light lossless compression of numeric variables (deterministic); dask-backed variables
    are stored in netCDF chunks equal to their dask chunks, so each chunk is written once."""
    encoding = {}
    for name, var in ds.variables.items():
        if var.dtype.kind in "fiub" and var.ndim > 0:
            encoding[name] = dict(_COMPRESSION)
            if var.chunks is not None:
                encoding[name]["chunksizes"] = tuple(max(1, int(c[0])) for c in var.chunks)
    return encoding


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``ds`` to ``path`` atomically (temporary name in the same directory + rename).

    Dask-backed variables are computed and written chunk by chunk (synchronous scheduler: one
    core, deterministic).
    """
    import dask

    _small_chunk_cache()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    try:
        with dask.config.set(scheduler="synchronous"):
            ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=_encoding(ds))
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_bytes(data: bytes, path: str | os.PathLike) -> Path:
    """Write ``data`` to ``path`` atomically (temporary name in the same directory + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_json(obj, path: str | os.PathLike) -> Path:
    """Write ``obj`` as strict JSON (no NaN/inf: use ``None``) to ``path`` atomically."""
    return write_bytes((json.dumps(obj, indent=1, allow_nan=False) + "\n").encode(), path)


def open_cube(path: str | os.PathLike, chunks: Mapping | str | None = None) -> xr.Dataset:
    """Open a cube lazily (dask chunks; ``chunks={}`` keeps the file's own chunking)."""
    _small_chunk_cache()
    return xr.open_dataset(path, engine="netcdf4", chunks={} if chunks is None else chunks)


def _shard_attrs(path: Path) -> dict:
    with xr.open_dataset(path, engine="netcdf4", create_default_indexes=False) as ds:
        return dict(ds.attrs)


def open_shards(paths: Sequence[str | os.PathLike], spec: Mapping) -> tuple[xr.Dataset, dict]:
    """Open a study's shards lazily as one Dataset along ``point``, in point order.

    Checks, from the shards' attrs only (no data is read), that they were computed from this
    specification (``config_sha256``) and that together they cover every point exactly once.

    Returns
    -------
    (xarray.Dataset, dict)
        The concatenated shards (dask arrays) and the summed ``n_invalid_<reason>`` counts.
    """
    _small_chunk_cache()
    expected = sha256_of(spec)
    shards = sorted(
        ((Path(p), _shard_attrs(Path(p))) for p in paths), key=lambda s: s[1]["point_start"]
    )
    position = 0
    counts: dict[str, int] = {}
    for path, attrs in shards:
        if attrs.get("config_sha256") != expected:
            raise ValueError(
                f"shard {path} was computed from another configuration "
                f"(config_sha256 {attrs.get('config_sha256')}, expected {expected}); "
                "delete it and rerun"
            )
        if attrs["point_start"] != position:
            raise ValueError(
                f"shard {path} starts at point {attrs['point_start']}, expected {position}: "
                "shards are missing or overlap"
            )
        position = int(attrs["point_stop"])
        for key, value in attrs.items():
            if key.startswith("n_invalid_"):
                counts[key] = counts.get(key, 0) + int(value)
    ds = xr.open_mfdataset(
        [str(p) for p, _ in shards],
        engine="netcdf4",
        combine="nested",
        concat_dim="point",
        data_vars="minimal",
        coords="minimal",
        compat="override",
        join="override",
        combine_attrs="drop_conflicts",
        chunks={},
        parallel=False,
        # no pandas index of `point` (8 bytes per point, loaded eagerly per shard)
        create_default_indexes=False,
    )
    return ds, counts


# --------------------------------------------------------------------------------------------
# Provenance
# --------------------------------------------------------------------------------------------


def git_commit(directory: str | os.PathLike | None = None) -> str:
    """Commit of the git work tree holding ``directory`` (default: the ipmc package).

    ``<sha>`` or ``<sha>+dirty`` (tracked files modified); ``"unknown (not a git repository)"``
    or ``"unknown (no commit yet)"`` when there is none; never raises.
    """
    where = Path(directory) if directory is not None else Path(ipmc.__file__).resolve().parent

    def git(*args):
        return subprocess.run(
            ["git", "-C", str(where), *args], capture_output=True, text=True, timeout=20
        )

    try:
        inside = git("rev-parse", "--is-inside-work-tree")
        if inside.returncode != 0:
            return "unknown (not a git repository)"
        head = git("rev-parse", "--verify", "--quiet", "HEAD")
        if head.returncode != 0:
            return "unknown (no commit yet)"
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return "unknown (git not available)"
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def package_versions(names: Sequence[str] = PROVENANCE_PACKAGES) -> dict[str, str]:
    """Versions of Python, ipmc and the packages ``names`` (``"absent"`` if missing)."""
    versions = {"python": platform.python_version(), "ipmc": ipmc.__version__}
    for name in names:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "absent"
    return versions


def provenance(command: str | None = None) -> dict[str, str]:
    """Global provenance attrs of a cube (CF ``source``/``history`` plus versions)."""
    now = _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()
    versions = package_versions()
    return {
        "source": f"ipmc {ipmc.__version__} (git {git_commit()})",
        "history": f"{now}: {command or 'ipmc.study.io.merge_shards'}",
        "date_created": now,
        "package_versions": " ".join(f"{k}={v}" for k, v in versions.items()),
    }
