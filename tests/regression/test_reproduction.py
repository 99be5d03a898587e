"""Regression: the seed's three-species comparison (ipmc.analysis.reproduction) and the
project's pinned values.

This is not a validation (tests/validation holds the independent references: closed forms,
limits, published numbers): the project's own values are pinned in
``data/reproduction_pinned.json``, computed once with the command stored in that file and
reviewed (the full table is in the file), so that an *unintended* change of the model's output
fails here. The seed's reported numbers, model.md section 5, are transcribed again here, by hand,
independently of ``ipmc.seed.SEED_VALUES``.

Tolerance of the pin: 1e-6 relative. The seed's numbers are mutually inconsistent (model.md
sec. 5), so no tolerance against them could validate the physics. Rounding differences between
machines/BLAS builds are ~1e-13; a physics change moves these numbers by far more than 1e-6.
When the physics or a default changes on purpose, regenerate the pin deliberately and review
the diff:

    .venv/bin/python tests/regression/test_reproduction.py --regenerate
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from ipmc import __version__
from ipmc.analysis.reproduction import NOTE_THRESHOLD, reproduce
from ipmc.seed import SEED_VALUES

PIN = Path(__file__).parent / "data" / "reproduction_pinned.json"
COMMAND = ".venv/bin/python tests/regression/test_reproduction.py --regenerate"

# model.md section 5, by hand: (quantity, species, value)
A, X, S = "aeshna_multicolor", "anax_parthenope_julius", "sympetrum_frequens"
MODEL_MD_TABLE = [
    ("wing length", A, 40), ("wing length", X, 53), ("wing length", S, 67),
    ("wing width", A, 10), ("wing width", X, 12), ("wing width", S, 6.6),
    ("wing mass", A, 240), ("wing mass", X, 382), ("wing mass", S, 265),
    ("peak tip deflection at 1 V", A, 1.12), ("peak tip deflection at 1 V", X, 5.98),
    ("peak tip deflection at 1 V", S, 12.54),
    ("frequency of the peak", A, 21), ("frequency of the peak", X, 10.8),
    ("frequency of the peak", S, 8.4), ("frequency of the peak", "validation_beam", 16),
    ("flapping angle at 1 V", A, 2), ("flapping angle at 1 V", X, 8),
    ("flapping angle at 1 V", S, 12),
    ("pitch of max lift at 3 m/s", A, 7.5), ("pitch of max lift at 3 m/s", X, 7.6),
    ("pitch of max lift at 3 m/s", S, 7.7),
    ("max lift vs speed at 6.5 deg", A, 0.06), ("max lift vs speed at 6.5 deg", X, 0.99),
    ("max lift vs speed at 6.5 deg", S, 1.16),
    ("speed of max lift", A, 7.1), ("speed of max lift", X, 5.1), ("speed of max lift", S, 4),
    ("thrust at the max-lift speed", A, 0.008), ("thrust at the max-lift speed", X, 0.01),
    ("thrust at the max-lift speed", S, 0.007),
    ("net lift of a pair at 5 V", A, 0.80), ("net lift of a pair", X, 1.2),
    ("net lift of a pair", S, 1.8),
]  # fmt: skip


@pytest.fixture(scope="module")
def rows():
    return reproduce()


def _key(row):
    return f"{row['quantity']} | {row['species']}"


def test_seed_values_are_model_md_section_5():
    stored = {(v.quantity, v.species): v.value for v in SEED_VALUES}
    assert len(stored) == len(SEED_VALUES) == len(MODEL_MD_TABLE)
    for quantity, species, value in MODEL_MD_TABLE:
        assert stored[(quantity, species)] == value, (quantity, species)
    assert all(v.source.startswith("seed ") for v in SEED_VALUES)


def test_table_shape_and_notes(rows):
    assert len(rows) == len(MODEL_MD_TABLE)
    for row in rows:
        assert set(row) == {
            "quantity",
            "species",
            "unit",
            "seed",
            "project",
            "ratio",
            "note",
            "source",
            "in_air",
            "in_air_ratio",
        }
        assert row["ratio"] == pytest.approx(row["project"] / row["seed"], rel=1e-15)
        if row["in_air"] is not None:
            assert row["in_air_ratio"] == pytest.approx(row["in_air"] / row["seed"], rel=1e-15)
        off = abs(row["ratio"] - 1.0) > NOTE_THRESHOLD
        assert bool(row["note"]) == off, _key(row)
        assert "\n" not in row["note"]


def test_the_motion_in_air_is_smaller_than_in_vacuo(rows):
    # the air damps the flapping (model.md sec. 3.8): at the seed's speeds of maximum lift the
    # amplitude in air is a fraction of the in-vacuo one, and the geometry rows are the same
    for row in rows:
        if row["quantity"] in ("peak tip deflection at 1 V", "flapping angle at 1 V"):
            assert 0 < row["in_air"] < 0.5 * row["project"], _key(row)
        if row["quantity"] in ("wing length", "wing width", "wing mass"):
            assert row["in_air"] == row["project"]
        if row["species"] == "validation_beam":
            assert row["in_air"] is None


def test_geometry_and_validation_beam_rows_agree(rows):
    # what the project takes from the seed (geometry, density) must come back unchanged, and
    # the default modulus is calibrated to the 16 Hz validation beam (model.md sec. 1)
    by_key = {_key(r): r for r in rows}
    for row in rows:
        if row["quantity"] in ("wing length", "wing width", "wing mass"):
            assert row["ratio"] == pytest.approx(1.0, abs=2e-3), _key(row)
    assert by_key["frequency of the peak | validation_beam"]["ratio"] == pytest.approx(1, abs=5e-3)


def test_pinned_project_values(rows):
    pin = json.loads(PIN.read_text())
    assert pin["command"] == COMMAND
    pinned = pin["project_values"]
    current = {_key(r): r["project"] for r in rows}
    assert set(current) == set(pinned)
    changed = {
        key: (pinned[key], value)
        for key, value in current.items()
        if not math.isclose(value, pinned[key], rel_tol=1e-6, abs_tol=1e-15)
    }
    assert not changed, f"values moved (pinned, now); regenerate deliberately: {changed}"


def test_cli_reproduce_json_matches_library(rows):
    out = subprocess.run(
        [sys.executable, "-m", "ipmc.cli", "reproduce", "--json"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    data = json.loads(out)
    assert [_key(r) for r in data["rows"]] == [_key(r) for r in rows]
    for cli_row, row in zip(data["rows"], rows, strict=True):
        assert cli_row["project"] == pytest.approx(row["project"], rel=1e-15)
        assert cli_row["note"] == row["note"]


def _regenerate():
    table = reproduce()
    PIN.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "command": COMMAND,
        "ipmc_version": __version__,
        "what": "project values of ipmc.analysis.reproduction.reproduce() with the defaults",
        "tolerance": "1e-6 relative (detects unintended changes; regenerate on purpose)",
        "project_values": {_key(r): r["project"] for r in table},
        "table": table,
    }
    PIN.write_text(json.dumps(payload, indent=1) + "\n")
    print(f"wrote {PIN}")


if __name__ == "__main__":
    if sys.argv[1:] != ["--regenerate"]:
        sys.exit(f"usage: {COMMAND}")
    _regenerate()
