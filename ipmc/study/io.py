"""Disk access of the study layer: sealed netCDF and JSON files with checksums.

The only :mod:`ipmc` module that touches disk. Every file it writes is

- **atomic**: written under a temporary name in the target directory
  (``.{name}.{host}.{pid}.{hex}.tmp``) and renamed when complete, so a file under its final name
  is always whole; a writer first deletes the stale temporaries of its target (left by a
  killed writer: one job writes a given path at a time), and
  :func:`remove_stale_temporaries` deletes those of dead writers under a folder (the
  workflow's ``onstart``);
- **checksummed**: netCDF variables with HDF5 Fletcher32 checksums on every chunk, so a flipped
  byte in the data fails the read of that chunk;
- **sealed**: a SHA-256 *content hash* (:func:`content_sha256`: every dimension, attribute and
  value, as stored) in the global attribute ``ipmc_sha256`` of a netCDF file, or in the key
  ``content_sha256`` of a JSON object, written last. It covers what Fletcher32 cannot (the
  chunk index, strings, scalars, attributes) and a file edited or swapped as a whole. A file
  without it is unfinished (its write was interrupted) or was not written here.

The readers (:func:`open_netcdf`, :func:`load_netcdf`, :func:`open_cube`, :func:`open_shards`,
:func:`read_json`) verify the seal before returning anything and raise :class:`CorruptFileError`,
one line naming the file and the fix, for a truncated, corrupt, unfinished or altered file.
Verification streams the data in blocks of :data:`HASH_BLOCK_BYTES`, so it needs no more memory
than a block; cubes are then opened and merged lazily with dask.

Every file also follows the CF-1.8 conventions (checked with the CF checker in the tests):
integer variables are stored as int32 (CF lists no 64-bit integers) when their values fit,
strings as character arrays, and coordinate variables carry no ``_FillValue``.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import socket
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from ipmc.study import lineage
from ipmc.study.config import result_spec, sha256_of

__all__ = [
    "HASH_ATTR",
    "JSON_HASH_KEY",
    "CorruptFileError",
    "WriteFailedError",
    "check_writable",
    "content_sha256",
    "load_netcdf",
    "open_cube",
    "open_netcdf",
    "open_shards",
    "read_json",
    "remove_stale_temporaries",
    "seal_netcdf",
    "verify_netcdf",
    "write_bytes",
    "write_json",
    "write_netcdf",
]

HASH_ATTR = "ipmc_sha256"
"""Global attribute of a finished netCDF file: its :func:`content_sha256`."""

JSON_HASH_KEY = "content_sha256"
"""Key of a finished JSON object: the SHA-256 of the canonical JSON of the other keys."""

_STATUS_ATTR = "ipmc_write_status"
_INCOMPLETE = "INCOMPLETE: interrupted or still being written by ipmc.study.io; not a result"

_COMPRESSION = {"zlib": True, "complevel": 1, "shuffle": True, "fletcher32": True}

CHUNK_CACHE_BYTES = 4 * 2**20
"""HDF5 chunk cache per open variable [bytes]. netCDF4's default, 64 MiB per variable and per
file, would keep a decompressed chunk of every variable of every open shard (a merge holds them
all open): the whole cube. Dask reads and writes whole chunks once, so no cache is needed."""

HASH_BLOCK_BYTES = 16 * 2**20
"""Most bytes of one variable read at once by :func:`content_sha256` [bytes]."""

_INT32 = np.iinfo(np.int32)

# What reading a damaged file raises: netCDF4/HDF5 errors (OSError, RuntimeError), and the
# exceptions of garbage sizes, types and bytes. MemoryError is left out: it is not evidence.
_READ_ERRORS = (OSError, RuntimeError, ValueError, IndexError, KeyError, TypeError, UnicodeError)


class CorruptFileError(OSError):
    """A file that this module wrote is truncated, corrupt, unfinished or was changed.

    The message is one line: the path, what is wrong and the fix (delete the file and rerun:
    the workflow rebuilds a missing file). ``path`` holds the file's path.
    """

    def __init__(self, path: str | os.PathLike, problem: str):
        self.path = Path(path)
        super().__init__(
            f"{self.path}: {problem}; delete this file and rerun snakemake, which rebuilds it"
        )


class WriteFailedError(OSError):
    """A file could not be written: the filesystem is full, read-only or not writable.

    The message is one line: the path, the cause and the fix. Nothing was replaced: the write
    went to a temporary, deleted again, and an existing result of that name is unchanged.
    """

    def __init__(self, path: str | os.PathLike, cause: str):
        self.path = Path(path)
        super().__init__(
            f"{self.path}: cannot be written: {cause}; nothing was replaced (existing results "
            "are intact) - fix that and rerun snakemake"
        )


# below this many free bytes after a failed write, the failure is the full disk (HDF5 reports
# it as "NetCDF: HDF error", without errno); a result file is at least kilobytes
_FULL_BELOW_BYTES = 1 << 20


def _write_fault(folder: Path, exc: BaseException) -> str | None:
    """The filesystem cause of a failed write into ``folder`` (checked before the temporary
    is deleted, while the disk is still full), or None when it is not the filesystem's."""
    errno_ = getattr(exc, "errno", None)
    causes = {
        errno.ENOSPC: "no space left on the device",
        errno.EDQUOT: "disk quota exceeded",
        errno.EROFS: "read-only file system",
        errno.EACCES: "permission denied",
        errno.EPERM: "permission denied",
    }
    if errno_ in causes:
        return causes[errno_]
    try:
        stat = os.statvfs(folder)
    except OSError:
        return None
    free = stat.f_bavail * stat.f_frsize
    if stat.f_flag & os.ST_RDONLY:
        return f"read-only file system ({folder})"
    if free < _FULL_BELOW_BYTES:
        return f"no space left on the device ({free} bytes free in {folder}; {exc})"
    if not os.access(folder, os.W_OK):
        return f"permission denied ({folder} is not writable)"
    return None


def _small_chunk_cache() -> None:
    """Applies to the files opened after the call."""
    import netCDF4

    netCDF4.set_chunk_cache(size=CHUNK_CACHE_BYTES)


# --------------------------------------------------------------------------------------------
# Temporary files
# --------------------------------------------------------------------------------------------


def _temporary(path: Path) -> Path:
    """``.{name}.{host}.{pid}.{hex}.tmp`` beside ``path`` (same filesystem: atomic rename)."""
    host = socket.gethostname().replace(".", "_") or "host"
    return path.with_name(f".{path.name}.{host}.{os.getpid()}.{uuid.uuid4().hex[:12]}.tmp")


def _writer_alive(tmp: Path) -> bool:
    """Whether the writer named in a temporary's name may still run (unknown host: yes)."""
    parts = tmp.name.rsplit(".", 4)  # [.name, host, pid, hex, tmp]
    if len(parts) != 5 or not parts[2].isdigit():
        return False  # an older naming (.name.hex.tmp): no writer to wait for
    if parts[1] != (socket.gethostname().replace(".", "_") or "host"):
        return True
    try:
        os.kill(int(parts[2]), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_temporaries_of(path: Path) -> None:
    """Delete the temporaries of ``path`` left by killed writers (the caller is its writer)."""
    if path.parent.is_dir():
        for tmp in path.parent.glob(f".{path.name}.*.tmp"):
            tmp.unlink(missing_ok=True)


def check_writable(folder: str | os.PathLike) -> None:
    """Refuse (:class:`WriteFailedError`, one line) a ``folder`` that exists and takes no new
    file: a run starting on a read-only or full results/ stops before its first job, instead
    of in Snakemake's removal of a job's old outputs (a traceback)."""
    root = Path(folder)
    if not root.is_dir():
        return
    probe = _temporary(root / "write_probe")
    try:
        with open(probe, "wb") as fh:
            fh.write(b"\0" * 4096)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        raise WriteFailedError(root, _write_fault(root, exc) or str(exc)) from None
    finally:
        try:
            probe.unlink(missing_ok=True)
        except OSError:
            pass


def remove_stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Delete every temporary under ``folder`` whose writer has died; returns them.

    A temporary of a writer on another host (a cluster node) is left to the next writer of its
    target, which deletes it before writing.
    """
    removed = []
    root = Path(folder)
    if not root.is_dir():
        return removed
    for tmp in root.rglob(".*.tmp"):
        if tmp.is_file() and not _writer_alive(tmp):
            try:
                tmp.unlink(missing_ok=True)
            except OSError:  # a read-only results/: its writer's job says so in one line
                continue
            removed.append(tmp)
    return removed


def _atomic(path: str | os.PathLike, write) -> Path:
    """Run ``write(tmp)`` on a temporary beside ``path``, then rename it to ``path``."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        _remove_temporaries_of(path)
    except OSError as exc:
        cause = _write_fault(_existing_parent(path), exc)
        if cause is None:
            raise
        raise WriteFailedError(path, cause) from exc
    tmp = _temporary(path)
    try:
        write(tmp)
        os.replace(tmp, path)
    except (OSError, RuntimeError) as exc:  # netCDF4/HDF5 raise RuntimeError without errno
        cause = _write_fault(path.parent, exc)
        if cause is None:
            raise
        raise WriteFailedError(path, cause) from exc
    finally:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:  # a read-only folder holds no temporary to delete
            pass
    return path


def _existing_parent(path: Path) -> Path:
    """The nearest folder of ``path`` that exists (whose filesystem a failed mkdir hit)."""
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    return folder


# --------------------------------------------------------------------------------------------
# netCDF: encoding, content hash, writing
# --------------------------------------------------------------------------------------------


def _int32_fits(var: xr.Variable) -> bool:
    if var.size == 0:
        return True
    lo, hi = np.min(var.data), np.max(var.data)
    if not isinstance(lo, np.generic):  # dask: two small reductions
        import dask

        lo, hi = dask.compute(lo, hi)
    return _INT32.min <= int(lo) and int(hi) <= _INT32.max


def _encoding(ds: xr.Dataset) -> dict:
    """Per variable: light lossless compression with Fletcher32 checksums (numeric and string
    arrays), netCDF chunks equal to the dask chunks (each written once), int64 as int32 when it
    fits, strings as character arrays, and no ``_FillValue`` on coordinates (CF-1.8)."""
    encoding = {}
    for name, var in ds.variables.items():
        enc: dict = {}
        kind = var.dtype.kind
        if kind in "OUS":
            enc["dtype"] = "S1"
        elif kind in "iu" and var.dtype.itemsize > 4 and _int32_fits(var):
            enc["dtype"] = "int32"
        if var.ndim > 0 and kind in "fiubOUS":
            enc.update(_COMPRESSION)
            if var.chunks is not None:
                enc["chunksizes"] = tuple(max(1, int(c[0])) for c in var.chunks)
        if name in ds.coords:
            enc["_FillValue"] = None
        encoding[name] = enc
    return encoding


def _attr_text(value) -> str:
    arr = np.asarray(value)
    kind = "str" if arr.dtype.kind in "OUS" else arr.dtype.str
    return json.dumps([kind, arr.tolist()], default=str)


def _blocks(var):
    """Index tuples that read ``var`` in C order, each at most about HASH_BLOCK_BYTES: whole
    trailing dimensions, a run of whole chunks along the first dimension that fits, one index
    along the dimensions before it."""
    shape = var.shape
    item = max(1, var.dtype.itemsize)
    chunking = var.chunking()
    chunks = shape if chunking == "contiguous" or not chunking else chunking
    axis = 0
    while axis < len(shape) - 1 and int(np.prod(shape[axis + 1 :], dtype=np.int64)) * item > (
        HASH_BLOCK_BYTES
    ):
        axis += 1
    row = int(np.prod(shape[axis + 1 :], dtype=np.int64)) * item
    step = max(1, int(chunks[axis]))
    rows = step * max(1, HASH_BLOCK_BYTES // max(1, row * step))
    for outer in np.ndindex(*shape[:axis]):
        for start in range(0, shape[axis], rows):
            yield (*outer, slice(start, start + rows))


def _hash_values(h, values) -> None:
    arr = np.asarray(values)
    if arr.dtype.kind == "O":  # variable-length strings
        for item in arr.ravel():
            b = str(item).encode("utf-8")
            h.update(len(b).to_bytes(8, "little") + b)
    else:
        h.update(np.ascontiguousarray(arr).tobytes())


def _content_sha256(nc) -> str:
    """SHA-256 of an open ``netCDF4.Dataset``: global attrs (but the seal), dimensions, and
    per variable its name, type, dimensions, attrs and stored values (no masking, no scaling)."""
    h = hashlib.sha256()
    for key in sorted(nc.ncattrs()):
        if key != HASH_ATTR:
            h.update(f"global {key}={_attr_text(nc.getncattr(key))}\n".encode())
    for name, dim in sorted(nc.dimensions.items()):
        h.update(f"dimension {name}={len(dim)}\n".encode())
    for name in sorted(nc.variables):
        var = nc.variables[name]
        var.set_auto_maskandscale(False)
        var.set_auto_chartostring(False)
        attrs = {k: _attr_text(var.getncattr(k)) for k in sorted(var.ncattrs())}
        h.update(f"variable {name} {var.dtype} {var.dimensions} {attrs}\n".encode())
        if var.ndim == 0:
            _hash_values(h, var[...])
            continue
        for index in _blocks(var):
            _hash_values(h, var[index])
    return h.hexdigest()


def _open_nc(path: Path, mode: str = "r"):
    import netCDF4

    try:
        return netCDF4.Dataset(path, mode)
    except FileNotFoundError:
        raise
    except _READ_ERRORS as exc:
        raise CorruptFileError(
            path, f"cannot be opened as netCDF-4 (truncated or corrupt: {exc})"
        ) from exc


def content_sha256(path: str | os.PathLike) -> str:
    """The content hash of a netCDF file (see the module docstring); CorruptFileError when its
    data cannot be read (a Fletcher32 checksum or decompression error)."""
    path = Path(path)
    _small_chunk_cache()
    with _open_nc(path) as nc:
        try:
            return _content_sha256(nc)
        except _READ_ERRORS as exc:
            raise CorruptFileError(
                path, f"data cannot be read (HDF5 checksum or decompression error: {exc})"
            ) from exc


def seal_netcdf(path: str | os.PathLike) -> str:
    """Store the content hash of the netCDF file ``path`` in it (global ``ipmc_sha256``);
    returns it. :func:`write_netcdf` does this last; a producer that edits a file in place
    (e.g. a test) seals it again."""
    path = Path(path)
    _small_chunk_cache()
    with _open_nc(path, "a") as nc:
        if _STATUS_ATTR in nc.ncattrs():
            nc.delncattr(_STATUS_ATTR)
        digest = _content_sha256(nc)
        nc.setncattr(HASH_ATTR, digest)
    return digest


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``ds`` to ``path`` atomically, checksummed and sealed (see the module docstring).

    Dask-backed variables are computed and written chunk by chunk (synchronous scheduler: one
    core, deterministic). While the temporary is written it carries the global attribute
    ``ipmc_write_status = "INCOMPLETE..."``; sealing replaces it by ``ipmc_sha256``.
    """
    import dask

    _small_chunk_cache()
    marked = ds.copy(deep=False)
    # a seal copied from the file ds was read from is not this file's: sealing writes a new one
    # nor is the job identity of that file (ipmc.study.lineage): the running job's, if any
    drop = (HASH_ATTR, _STATUS_ATTR, lineage.JOB_ATTR, lineage.JOB_SHA_ATTR)
    attrs = {k: v for k, v in ds.attrs.items() if k not in drop}
    marked.attrs = {**attrs, **lineage.job_attrs(), _STATUS_ATTR: _INCOMPLETE}

    def write(tmp: Path) -> None:
        with dask.config.set(scheduler="synchronous"):
            marked.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=_encoding(ds))
        seal_netcdf(tmp)

    return _atomic(path, write)


# --------------------------------------------------------------------------------------------
# netCDF: verified readers
# --------------------------------------------------------------------------------------------


def verify_netcdf(path: str | os.PathLike) -> Path:
    """Check that ``path`` is a whole, sealed netCDF file whose content matches its seal.

    Raises
    ------
    FileNotFoundError
        When there is no file.
    CorruptFileError
        When it is truncated or corrupt (cannot be opened, a chunk fails its Fletcher32
        checksum), unfinished (no seal: the write was interrupted, or another program wrote it)
        or changed since it was written (content hash mismatch).
    """
    path = Path(path)
    _small_chunk_cache()
    with _open_nc(path) as nc:
        try:
            attrs = nc.ncattrs()
        except (*_READ_ERRORS, AttributeError) as exc:  # a damaged attribute header
            raise CorruptFileError(path, f"its attributes cannot be read (corrupt: {exc})") from exc
        if HASH_ATTR not in attrs:
            why = (
                "its write was interrupted"
                if _STATUS_ATTR in attrs
                else "it was not written by ipmc.study.io, or by an older version"
            )
            raise CorruptFileError(path, f"unfinished file: no content hash ({why})")
        try:
            stored = str(nc.getncattr(HASH_ATTR))
            stamp = {
                k: nc.getncattr(k) for k in (lineage.JOB_ATTR, lineage.JOB_SHA_ATTR) if k in attrs
            }
            actual = _content_sha256(nc)
        except (*_READ_ERRORS, AttributeError) as exc:
            raise CorruptFileError(
                path, f"data cannot be read (HDF5 checksum or decompression error: {exc})"
            ) from exc
    if actual != stored:
        raise CorruptFileError(
            path,
            f"content does not match its hash (changed after it was written: {actual[:12]} "
            f"!= {stored[:12]})",
        )
    foreign = lineage.problem(path, stamp.get(lineage.JOB_SHA_ATTR), stamp.get(lineage.JOB_ATTR))
    if foreign:
        raise CorruptFileError(path, foreign)
    return path


def open_netcdf(path: str | os.PathLike, chunks: Mapping | str | None = None) -> xr.Dataset:
    """Verify (:func:`verify_netcdf`) and open a netCDF file written by :func:`write_netcdf`;
    lazily with dask when ``chunks`` is given (``{}``: the file's own chunks). The seal is
    dropped from the returned attrs."""
    path = verify_netcdf(path)
    try:
        ds = xr.open_dataset(path, engine="netcdf4", chunks=chunks)
    except _READ_ERRORS as exc:
        raise CorruptFileError(path, f"cannot be read by xarray ({exc})") from exc
    ds.attrs.pop(HASH_ATTR, None)  # verified; it would not be the seal of a derived dataset
    return ds


def load_netcdf(path: str | os.PathLike) -> xr.Dataset:
    """Verify, read whole into memory and close a netCDF file (small files)."""
    with open_netcdf(path) as ds:
        return ds.load()


def open_cube(path: str | os.PathLike, chunks: Mapping | str | None = None) -> xr.Dataset:
    """Verify and open a cube lazily (dask chunks; ``chunks={}`` keeps the file's own)."""
    return open_netcdf(path, chunks={} if chunks is None else chunks)


def _flag_counts(nc, path: Path, name: str) -> dict[str, int]:
    """Points per flag meaning of the CF flag variable ``name`` (``flag_values`` and
    ``flag_meanings``), counted in its data block by block; a value that is no flag is refused."""
    var = nc.variables[name]
    var.set_auto_maskandscale(False)
    codes = np.atleast_1d(var.getncattr("flag_values")).tolist()
    meanings = str(var.getncattr("flag_meanings")).split()
    found: dict[int, int] = {}
    for index in _blocks(var):
        values, counts = np.unique(np.asarray(var[index]), return_counts=True)
        for value, count in zip(values.tolist(), counts.tolist(), strict=True):
            found[value] = found.get(value, 0) + count
    unknown = sorted(set(found) - set(codes))
    if unknown:
        raise ValueError(f"{path}: {name} holds {unknown}, which are not its flag_values {codes}")
    return {m: found.get(c, 0) for c, m in zip(codes, meanings, strict=True)}


def _verified_shard(path: Path) -> tuple[dict, dict[str, int]]:
    """A verified shard's attrs and its ``n_invalid_<reason>`` counted in its data (checked
    against the counts its writer recorded in the attrs)."""
    verify_netcdf(path)
    with _open_nc(path) as nc:
        attrs = {k: nc.getncattr(k) for k in nc.ncattrs()}
        counts = {
            f"n_invalid_{meaning}": n
            for meaning, n in _flag_counts(nc, path, "invalid_reason").items()
            if meaning != "ok"
        }
    recorded = {k: int(attrs[k]) for k in counts if k in attrs}
    if recorded != counts:
        raise ValueError(
            f"{path}: its attrs count {recorded} invalid points, its invalid_reason data {counts}"
        )
    return attrs, counts


def open_shards(paths: Sequence[str | os.PathLike], spec: Mapping) -> tuple[xr.Dataset, dict]:
    """Open a study's shards lazily as one Dataset along ``point``, in point order.

    Verifies every shard (:func:`verify_netcdf`) and counts its invalid points in its
    ``invalid_reason`` data (CF flags; they must agree with the counts in its attrs), then checks
    from the attrs that the shards were computed from this specification (``config_sha256`` of
    :func:`ipmc.study.config.result_spec`) and that together they cover every point exactly
    once.

    Returns
    -------
    (xarray.Dataset, dict)
        The concatenated shards (dask arrays) and the ``n_invalid_<reason>`` counts summed over
        the shards' data.
    """
    _small_chunk_cache()
    expected = sha256_of(result_spec(spec))
    shards = sorted(
        ((Path(p), *_verified_shard(Path(p))) for p in paths),
        key=lambda s: int(s[1]["point_start"]),
    )
    position = 0
    counts: dict[str, int] = {}
    for path, attrs, found in shards:
        if attrs.get("config_sha256") != expected:
            raise ValueError(
                f"shard {path} was computed from another configuration "
                f"(config_sha256 {attrs.get('config_sha256')}, expected {expected}); "
                "delete it and rerun"
            )
        if int(attrs["point_start"]) != position:
            raise ValueError(
                f"shard {path} starts at point {attrs['point_start']}, expected {position}: "
                "shards are missing or overlap"
            )
        position = int(attrs["point_stop"])
        for key, value in found.items():
            counts[key] = counts.get(key, 0) + value
    ds = xr.open_mfdataset(
        [str(p) for p, _, _ in shards],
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
    ds.attrs.pop(HASH_ATTR, None)
    return ds, counts


# --------------------------------------------------------------------------------------------
# JSON and bytes
# --------------------------------------------------------------------------------------------


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"cannot store {type(obj).__name__} in JSON")


def _json_sha256(obj: Mapping) -> str:
    return sha256_of({k: v for k, v in obj.items() if k != JSON_HASH_KEY})


def write_json(obj: Mapping, path: str | os.PathLike) -> Path:
    """Write the mapping ``obj`` as strict JSON (no NaN/inf: use ``None``; numpy scalars and
    arrays become numbers and lists) to ``path`` atomically, sealed with ``content_sha256``."""
    if not isinstance(obj, Mapping):
        raise TypeError(f"obj must be a mapping (a JSON object), got {type(obj).__name__}")
    if JSON_HASH_KEY in obj:
        raise ValueError(f"key {JSON_HASH_KEY!r} is reserved for ipmc.study.io; remove it")
    obj = {k: v for k, v in obj.items() if k not in (lineage.JOB_ATTR, lineage.JOB_SHA_ATTR)}
    obj.update(lineage.job_attrs())  # the running job's identity (ipmc.study.lineage), if any
    text = json.dumps(obj, indent=1, allow_nan=False, default=_json_default)
    plain = json.loads(text)  # the hash is of what a reader parses
    sealed = {**plain, JSON_HASH_KEY: _json_sha256(plain)}
    return write_bytes((json.dumps(sealed, indent=1, allow_nan=False) + "\n").encode(), path)


def read_json(path: str | os.PathLike) -> dict:
    """Read a JSON object written by :func:`write_json`, verified; without its seal key.

    Raises CorruptFileError when the file is truncated or corrupt (not valid JSON), unsealed or
    changed since it was written.
    """
    path = Path(path)
    raw = path.read_bytes()
    try:
        obj = json.loads(raw.decode("utf-8"))
    except (UnicodeError, ValueError) as exc:
        raise CorruptFileError(path, f"not valid JSON (truncated or corrupt: {exc})") from exc
    if not isinstance(obj, dict) or JSON_HASH_KEY not in obj:
        raise CorruptFileError(
            path,
            "unfinished file: no content hash (not written by ipmc.study.io, or by an older "
            "version)",
        )
    if obj[JSON_HASH_KEY] != _json_sha256(obj):
        raise CorruptFileError(
            path, "content does not match its hash (changed after it was written)"
        )
    foreign = lineage.problem(path, obj.get(lineage.JOB_SHA_ATTR), obj.get(lineage.JOB_ATTR))
    if foreign:
        raise CorruptFileError(path, foreign)
    stamp = (JSON_HASH_KEY, lineage.JOB_ATTR, lineage.JOB_SHA_ATTR)
    return {k: v for k, v in obj.items() if k not in stamp}


def write_bytes(data: bytes, path: str | os.PathLike) -> Path:
    """Write ``data`` to ``path`` atomically (temporary name in the same directory + rename).

    For files no stage reads back (the HTML report, figures); data files go through
    :func:`write_netcdf` or :func:`write_json`, which seal them.
    """

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())

    return _atomic(path, write)
