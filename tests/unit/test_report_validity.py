"""The report's section "Where each model holds": the measured limits as the files state them."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import ipmc
from ipmc.physics import validity as strip
from ipmc.report import reader as R
from ipmc.report.blocks import Figure, Note, Paragraph, Section, Table
from ipmc.report.sections import validity
from ipmc.study.io import CorruptFileError

FILE = Path(ipmc.__file__).parent / "data" / "validity_limit.json"


def _section(inputs: dict, tmp_path) -> Section:
    study = R.load_study(inputs, {}, tmp_path, {})
    sec = Section("validity", "Where each model holds")
    validity.build(study, sec)
    return sec


def test_the_section_states_the_files_limits_with_their_evidence(tmp_path):
    sec = _section({R.BEAM_VALIDITY: str(FILE)}, tmp_path)
    summary = json.loads(FILE.read_text())["summary"]  # read here without the project's reader
    paragraphs = [b.text for b in sec.blocks if isinstance(b, Paragraph)]
    shown = [float(x) for x in re.findall(r"up to ([0-9.]+) deg", paragraphs[0])]
    # the text shows 3 significant digits: within half a unit of the third
    expected = [summary["linear_limit_deg"], summary["fast_limit_deg"]]
    assert shown == pytest.approx(expected, rel=5e-3)
    (fig,) = [b for b in sec.blocks if isinstance(b, Figure)]
    assert fig.image.width > 400 and fig.image.png.startswith(b"\x89PNG")
    (table,) = [b for b in sec.blocks if isinstance(b, Table)]
    cells = {r[0].text + " / " + r[1].text: r[2] for r in table.rows}
    linear = cells["linear beam / flapping angle at most"]
    assert linear.value == summary["linear_limit_deg"]  # the cell holds the file's number
    assert json.loads(linear.source)["json"] == ["summary", "linear_limit_deg"]
    for method, bound in strip.MAX_PLUNGE_RATIO.items():
        assert cells[f"strip theory ({method}) / tip plunge ratio hd/U at most"].value == bound


def test_the_package_file_is_read_when_no_input_names_it(tmp_path):
    sec = _section({}, tmp_path)
    assert [b for b in sec.blocks if isinstance(b, Figure)]  # package data, not a pipeline file


def test_without_the_file_only_the_strip_bounds_are_stated(tmp_path, monkeypatch):
    monkeypatch.setattr(R, "_BEAM_VALIDITY_FILE", "data/no_such_file.json")
    sec = _section({}, tmp_path)
    assert not [b for b in sec.blocks if isinstance(b, Figure)]
    (note,) = [b for b in sec.blocks if isinstance(b, Note)]
    assert "beam_validity" in note.text
    (table,) = [b for b in sec.blocks if isinstance(b, Table)]
    assert [r[0].text for r in table.rows] == [
        *(f"strip theory ({m})" for m in strip.MAX_PLUNGE_RATIO),
        "strip theory",
        "strip theory",
    ]


def test_a_changed_limit_file_is_refused(tmp_path):
    doc = json.loads(FILE.read_text())
    doc["summary"]["linear_limit_deg"] = 40.0  # edited by hand: the seal no longer matches
    bad = tmp_path / "validity_limit.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(CorruptFileError, match="does not match its hash"):
        R.load_study({R.BEAM_VALIDITY: str(bad)}, {}, tmp_path, {})


def test_the_design_searchs_handover_to_the_fast_model_is_stated(tmp_path):
    from tests.fixtures.synthetic_design import write_design_front

    path = write_design_front(tmp_path)
    study = R.load_study(
        {R.BEAM_VALIDITY: str(FILE), R.DESIGN: str(path)},
        {"design": {"enabled": True}},
        tmp_path,
        {},
    )
    sec = Section("validity", "Where each model holds")
    validity.build(study, sec)
    paragraphs = [b.text for b in sec.blocks if isinstance(b, Paragraph)]
    (handover,) = [p for p in paragraphs if "took over from the linear beam" in p]
    ds = study.ds(R.DESIGN)
    assert f"{int(ds.attrs['n_large_amplitude']):,} of its" in handover
    assert f"{int(ds.attrs['n_beyond_fast_model']):,} lay beyond" in handover
    assert "reaches 5.00 %" in handover  # three significant digits
    # without the design file the section says nothing about it
    sec = _section({R.BEAM_VALIDITY: str(FILE)}, tmp_path)
    assert not [b for b in sec.blocks if isinstance(b, Paragraph) and "took over" in b.text]
