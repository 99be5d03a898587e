"""Unit tests of ipmc.study.io: atomic writes, lazy shard merge (provenance:
tests/unit/test_provenance.py)."""

from __future__ import annotations

import copy
from pathlib import Path

import dask.array
import numpy as np
import pytest
import xarray as xr
import yaml

from ipmc.stages.cubes import merge_shards
from ipmc.study import cube, experiments, io
from ipmc.study.config import check_config, result_spec, sha256_of, study_spec
from tests.fixtures.tiny_config import tiny_config

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow/schemas/config.schema.yaml"
TEST_CONFIG = tiny_config()


def _spec(name: str, **changes) -> dict:
    config = copy.deepcopy(TEST_CONFIG)
    config["studies"][name].update(changes)
    return study_spec(check_config(config, SCHEMA), name)


def _write_shards(spec, directory: Path) -> list[Path]:
    paths = []
    for c in range(experiments.n_chunks(spec)):
        paths.append(io.write_netcdf(cube.evaluate_chunk(spec, c), directory / f"{c}.nc"))
    return paths


# -- atomic writes ------------------------------------------------------------------------------


def test_write_is_atomic_and_leaves_no_temporary(tmp_path):
    ds = xr.Dataset({"x": ("point", np.arange(5.0))})
    target = io.write_netcdf(ds, tmp_path / "sub" / "a.nc")
    assert [p.name for p in target.parent.iterdir()] == ["a.nc"]
    xr.testing.assert_identical(io.load_netcdf(target), ds)


def test_failed_write_keeps_the_old_file_and_cleans_up(tmp_path, monkeypatch):
    target = io.write_netcdf(xr.Dataset({"x": ("p", [1.0])}), tmp_path / "a.nc")
    before = target.read_bytes()

    def crash(self, path, **kwargs):
        Path(path).write_bytes(b"partial")  # a half-written temporary
        raise OSError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", crash)
    with pytest.raises(OSError, match="disk full"):
        io.write_netcdf(xr.Dataset({"x": ("p", [2.0])}), target)
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["a.nc"]


# -- shards and merge ---------------------------------------------------------------------------


def test_merge_is_lazy_ordered_and_equals_the_in_memory_cube(tmp_path):
    spec = _spec("operating_grid")
    paths = _write_shards(spec, tmp_path)
    shards, counts = io.open_shards(list(reversed(paths)), spec)
    assert isinstance(shards["lift"].data, dask.array.Array)  # nothing loaded yet
    np.testing.assert_array_equal(shards["point"], np.arange(72))  # sorted by point_start
    shards.close()

    out = merge_shards(list(reversed(paths)), spec, tmp_path / "cube.nc", command="pytest")
    merged = io.open_cube(out)
    assert isinstance(merged["lift"].data, dask.array.Array)
    memory = xr.concat(
        [cube.evaluate_chunk(spec, c) for c in range(3)], "point", combine_attrs="drop_conflicts"
    )
    expected = cube.assemble_cube(memory, spec, {}, counts)
    xr.testing.assert_equal(merged.load(), expected.load())
    assert merged.attrs["history"].endswith(": pytest")
    assert merged["species"].values.tolist() == ["anax_parthenope_julius", "sympetrum_frequens"]
    merged.close()


def test_merge_refuses_missing_or_foreign_shards(tmp_path):
    spec = _spec("operating_grid")
    paths = _write_shards(spec, tmp_path)
    with pytest.raises(ValueError, match="starts at point 60, expected 30"):
        io.open_shards([paths[0], paths[2]], spec)
    other = _spec("operating_grid", speed={"values": [2.0, 3.0, 4.0]})
    with pytest.raises(ValueError, match="computed from another configuration"):
        io.open_shards(paths, other)


def test_cube_round_trips_flags_strings_and_attrs(tmp_path):
    spec = _spec("material_sweeps")
    out = merge_shards(_write_shards(spec, tmp_path), spec, tmp_path / "ms.nc")
    with xr.open_dataset(out) as ds:
        assert ds["valid"].dtype == bool
        assert ds["sweep"].values[0] == "youngs_modulus"
        assert list(ds["invalid_reason"].attrs["flag_values"]) == list(cube.REASONS)
        assert ds.attrs["config_sha256"] == sha256_of(result_spec(spec))
        assert yaml.safe_load(ds.attrs["config"])["name"] == "material_sweeps"
