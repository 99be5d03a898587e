"""Job identities of pipeline files (ipmc.study.lineage through ipmc.study.io): a file written
inside a job carries its identity, and a read that expects another refuses it in one line."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from ipmc.study import io, lineage


@pytest.fixture(autouse=True)
def no_job():
    yield
    lineage.set_job(None)
    lineage.expect(None)


def _identity(seed: int) -> dict:
    return lineage.job_identity("merge_monte_carlo", {"spec": {"seed": seed, "n": 2}, "code": "ab"})


def _dataset() -> xr.Dataset:
    return xr.Dataset({"x": ("point", np.arange(3.0))}, attrs={"title": "t"})


def test_expected_is_not_part_of_the_identity_and_lists_become_json():
    a = lineage.job_identity("r", {"spec": {"b": (1, 2)}, "expected": {"f": 1}})
    assert a == {"rule": "r", "params": {"spec": {"b": [1, 2]}}, "inputs": {}}


def test_a_file_written_in_a_job_carries_its_identity_inside_the_seal(tmp_path):
    lineage.set_job(_identity(1))
    io.write_netcdf(_dataset(), tmp_path / "a.nc")
    io.write_json({"k": 1}, tmp_path / "a.json")
    ds = io.load_netcdf(tmp_path / "a.nc")
    assert ds.attrs[lineage.JOB_SHA_ATTR] == lineage.job_attrs()[lineage.JOB_SHA_ATTR]
    assert io.read_json(tmp_path / "a.json") == {"k": 1}  # the stamp is not the document's
    # outside a job, a rewrite drops an identity copied from the file it was read from
    lineage.set_job(None)
    io.write_netcdf(ds, tmp_path / "b.nc")
    assert lineage.JOB_SHA_ATTR not in io.load_netcdf(tmp_path / "b.nc").attrs


@pytest.mark.parametrize("suffix", ["nc", "json"])
def test_a_file_of_another_identity_is_refused_naming_what_differs(tmp_path, suffix):
    path = tmp_path / f"cube.{suffix}"
    lineage.set_job(_identity(7))  # another clone's job: seed 7
    if suffix == "nc":
        io.write_netcdf(_dataset(), path)
    else:
        io.write_json({"k": 1}, path)
    lineage.set_job(None)
    read = io.load_netcdf if suffix == "nc" else io.read_json
    read(path)  # nothing expected: read as before
    lineage.expect({str(path): _identity(7)})
    read(path)  # what this config asks for
    lineage.expect({str(path): _identity(42)})
    with pytest.raises(io.CorruptFileError) as info:
        read(path)
    message = str(info.value)
    assert message.startswith(f"{path}: a foreign file, made from another config or code")
    assert "params.spec.seed: 7 in the file, 42 asked for" in message
    assert message.endswith("delete this file and rerun snakemake, which rebuilds it")
    assert "\n" not in message


def test_a_file_made_by_no_job_is_refused_where_a_job_identity_is_expected(tmp_path):
    path = tmp_path / "a.nc"
    io.write_netcdf(_dataset(), path)  # no job: no stamp (an older version, another program)
    lineage.expect({str(path): _identity(1)})
    with pytest.raises(io.CorruptFileError, match="made by no job of this workflow"):
        io.verify_netcdf(path)


def test_differences_are_cut_to_the_first_three_leaves():
    found = {"a": 1, "b": {"c": [1, 2], "d": "x" * 100}, "e": 3, "f": 4}
    wanted = {"a": 2, "b": {"c": [1, 3], "d": "y" * 100}, "e": 4, "g": 5}
    out = lineage.differences(found, wanted)
    assert out[0] == "a: 1 in the file, 2 asked for"
    assert out[1] == "b.c: [1, 2] in the file, [1, 3] asked for"
    assert out[2].startswith('b.d: "xxx') and "..." in out[2] and len(out) == 3
