"""Damaged files are refused in one line naming them, never read as results.

Real byte edits of real shards (:func:`ipmc.study.cube.evaluate_chunk` written by
:func:`ipmc.study.io.write_netcdf`): flipped bytes with the size and mtime kept, truncation, an
unfinished write (a writer killed mid-write, in a subprocess), edited attrs; the same for JSON.
The reference of every check is the file as it was written (the original bytes and the dataset
that was written), not the code under test.
"""

from __future__ import annotations

import copy
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import zlib
from collections import Counter
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr

from ipmc.stages.cubes import merge_shards
from ipmc.study import cube, experiments, io
from ipmc.study.config import check_config, study_spec
from tests.fixtures.tiny_config import tiny_config

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow/schemas/config.schema.yaml"
SEED = 20261214  # of the random byte positions below (reported on failure)


def _spec(name: str = "operating_grid") -> dict:
    config = tiny_config()
    return study_spec(check_config(copy.deepcopy(config), SCHEMA), name)


@pytest.fixture(scope="module")
def shards(tmp_path_factory) -> list[Path]:
    """Every shard of the tiny operating grid (3 chunks), as the workflow writes them."""
    spec, folder = _spec(), tmp_path_factory.mktemp("shards")
    return [
        io.write_netcdf(cube.evaluate_chunk(spec, c), folder / f"{c}.nc")
        for c in range(experiments.n_chunks(spec))
    ]


@pytest.fixture(scope="module")
def shard(shards):
    """Shard 0: its path, its bytes and the dataset written."""
    return shards[0], shards[0].read_bytes(), cube.evaluate_chunk(_spec(), 0)


def _rewrite(path: Path, data: bytes, stat: os.stat_result) -> None:
    """Put ``data`` in ``path`` with the original mtime (a silent bit rot, not an edit)."""
    path.write_bytes(data)
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))


def _zlib_streams(data: bytes) -> list[tuple[int, int]]:
    """(offset, length) of every zlib stream in the file: the compressed data chunks
    (complevel 1 streams start with 0x78 0x01; each must decompress to its end)."""
    found, i = [], data.find(b"\x78\x01")
    while i >= 0:
        d = zlib.decompressobj()
        try:
            d.decompress(data[i:])
            if d.eof:
                found.append((i, len(data) - i - len(d.unused_data)))
        except zlib.error:
            pass
        i = data.find(b"\x78\x01", i + 1)
    return found


def _refused(path: Path, exc: io.CorruptFileError) -> str:
    message = str(exc)
    assert message.startswith(f"{path}: ") and "\n" not in message, message
    assert "delete this file and rerun" in message
    return message


def test_every_array_is_checksummed_and_the_encoding_is_cf(shard):
    path, _, ds = shard
    with netCDF4.Dataset(path) as nc:
        assert nc.getncattr(io.HASH_ATTR) == io.content_sha256(path)
        for name, var in nc.variables.items():
            assert var.ndim == 0 or var.filters()["fletcher32"], name
            assert var.dtype != np.int64, name  # CF-1.8 lists no 64-bit integers
        assert nc["point"].dtype == np.int32 and "_FillValue" not in nc["point"].ncattrs()
    xr.testing.assert_identical(io.load_netcdf(path), ds)


def test_flipped_bytes_are_refused_or_change_nothing(shard, tmp_path):
    """Bytes flipped anywhere in the file: refused, or the file reads exactly as written (the
    flip hit unused space: HDF5 reserves room in object headers and B-tree nodes)."""
    _, data, ds = shard
    path = tmp_path / "0.nc"
    path.write_bytes(data)
    stat = path.stat()
    rng = np.random.default_rng(SEED)
    streams = _zlib_streams(data)
    assert len(streams) == len(ds.variables)  # one compressed chunk per variable
    # every data chunk once, inside its stream, then positions anywhere in the file
    targeted = [int(o + rng.integers(2, n)) for o, n in streams]
    anywhere = [int(i) for i in rng.choice(len(data), 40, replace=False)]
    outcomes = Counter()
    for i, offset in enumerate(targeted + anywhere):
        bad = bytearray(data)
        bad[offset] ^= int(rng.integers(1, 256))
        _rewrite(path, bytes(bad), stat)
        try:
            io.verify_netcdf(path)
        except io.CorruptFileError as exc:
            message = _refused(path, exc)
            outcomes["refused: " + message.split(": ", 2)[1][:24]] += 1
            continue
        assert i >= len(targeted), f"flip in a data chunk at byte {offset} accepted (seed {SEED})"
        xr.testing.assert_identical(io.load_netcdf(path), ds)
        outcomes["unused byte"] += 1
    print(f"seed {SEED}: {dict(outcomes)}")
    assert outcomes["unused byte"] < len(anywhere)


@pytest.mark.parametrize("fraction", [0.0, 0.1, 0.5, 0.9, 0.999])
def test_a_truncated_shard_stops_the_merge_in_one_line(shards, tmp_path, fraction):
    paths = [tmp_path / p.name for p in shards]
    for src, dst in zip(shards, paths, strict=True):
        dst.write_bytes(src.read_bytes())
    data = paths[1].read_bytes()
    paths[1].write_bytes(data[: int(fraction * len(data))])
    with pytest.raises(io.CorruptFileError) as info:
        merge_shards(paths, _spec(), tmp_path / "cube.nc")
    _refused(paths[1], info.value)
    assert not (tmp_path / "cube.nc").exists()


def test_a_changed_attribute_or_value_is_refused(shard, tmp_path):
    _, data, _ = shard
    for edit in ("attr", "value"):
        path = tmp_path / f"{edit}.nc"
        path.write_bytes(data)
        with netCDF4.Dataset(path, "a") as nc:
            if edit == "attr":
                nc.setncattr("n_invalid_solver_error", 7)
            else:
                nc["invalid_reason"][3] = -127  # what the reported corruption read as
        with pytest.raises(io.CorruptFileError, match="does not match its hash") as info:
            io.open_shards([path], _spec())
        _refused(path, info.value)


WRITER = textwrap.dedent(
    """
    import sys, time
    import dask.array as da, numpy as np, xarray as xr
    from ipmc.study import io

    def slow(block):
        time.sleep(0.2)
        return block

    data = da.ones((400, 1000), chunks=(10, 1000)).map_blocks(slow)
    io.write_netcdf(xr.Dataset({"lift": (("point", "x"), data)}), sys.argv[1])
    """
)


def test_a_writer_killed_mid_write_leaves_no_result(tmp_path):
    """SIGKILL during a real write: no file under the final name, an unfinished temporary that
    no reader accepts and that the next write (or the workflow's onstart) deletes."""
    target = tmp_path / "cube.nc"
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(target)])
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".cube.nc.*.tmp")):
        assert proc.poll() is None and time.monotonic() < deadline, "no temporary appeared"
        time.sleep(0.05)
    time.sleep(1.0)  # well inside the ~8 s of writing
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not target.exists()
    (tmp,) = tmp_path.glob(".cube.nc.*.tmp")
    with pytest.raises(io.CorruptFileError, match=r"unfinished file.*interrupted") as info:
        io.open_netcdf(tmp)
    _refused(tmp, info.value)
    with xr.open_dataset(tmp) as ds:  # a plain reader is told so too
        assert ds.attrs["ipmc_write_status"].startswith("INCOMPLETE")
    assert io.remove_stale_temporaries(tmp_path) == [tmp]  # its writer is dead
    assert not tmp.exists()


def test_the_next_write_deletes_leftover_temporaries(tmp_path):
    target = tmp_path / "a.nc"
    left = tmp_path / ".a.nc.otherhost.12.0123456789ab.tmp"  # a node's killed writer
    left.write_bytes(b"partial")
    io.write_netcdf(xr.Dataset({"x": ("p", [1.0])}), target)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.nc"]


def test_a_live_writers_temporary_is_kept(tmp_path):
    host = io._temporary(tmp_path / "a.nc").name.split(".")[3]
    mine = tmp_path / f".a.nc.{host}.{os.getpid()}.0123456789ab.tmp"
    mine.write_bytes(b"being written")
    assert io.remove_stale_temporaries(tmp_path) == []
    assert mine.exists()


def test_json_is_sealed_and_checked(tmp_path):
    path = io.write_json({"lift": np.float64(1.5), "rows": np.arange(3)}, tmp_path / "a.json")
    assert io.read_json(path) == {"lift": 1.5, "rows": [0, 1, 2]}
    text = path.read_text()
    for name, bad in {
        "truncated": text[: len(text) // 2],
        "edited": text.replace("1.5", "1.6"),
        "unsealed": json.dumps({"lift": 1.5}),
    }.items():
        broken = tmp_path / f"{name}.json"
        broken.write_text(bad)
        with pytest.raises(io.CorruptFileError) as info:
            io.read_json(broken)
        _refused(broken, info.value)
    with pytest.raises(TypeError, match="mapping"):
        io.write_json([1, 2], tmp_path / "list.json")


def test_a_sealed_shard_must_agree_with_its_own_counts_and_flags(shard, tmp_path):
    """A shard whose writer went wrong (sealed, but its data disagree with its attrs, or hold a
    value that is no flag) is refused by name too: the cube's counts come from the data."""
    _, data, _ = shard
    for edit, message in (("count", "its attrs count"), ("flag", "not its flag_values")):
        path = tmp_path / f"{edit}.nc"
        path.write_bytes(data)
        with netCDF4.Dataset(path, "a") as nc:
            if edit == "count":
                nc.setncattr("n_invalid_solver_error", 7)
            else:
                nc["invalid_reason"][3] = -127
        io.seal_netcdf(path)
        with pytest.raises(ValueError, match=message) as info:
            io.open_shards([path], _spec())
        assert str(info.value).startswith(f"{path}: ")
