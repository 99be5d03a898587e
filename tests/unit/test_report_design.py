"""Section "Beyond the three species" (ipmc.report.sections.design) and its facts.

Built from synthetic front.nc files (tests.fixtures.synthetic_design) whose optimum is placed at
a bound or inside, whose robustness is low or high and whose towed front has negative powers:
the sentences must follow (the expected words are written out here, not computed by the
section). The table's cells are re-read from the file with netCDF4, independently of ipmc.
"""

from __future__ import annotations

import json
import math

import netCDF4
import numpy as np
import pytest

from ipmc.report import facts
from ipmc.report import figures as F
from ipmc.report.blocks import Section, Table
from ipmc.report.reader import load_study
from ipmc.report.sections import SECTION_TITLES
from ipmc.report.sections import design as D
from tests.fixtures.synthetic_design import (
    DesignScenario,
    write_design_front,
    write_design_uvlm,
)

GRAM_FORCE = 9.80665e-3  # [N] CGPM 1901, written out: the independent reference


@pytest.fixture
def cheap_png(monkeypatch):
    import matplotlib.pyplot as plt

    png = F.encode(plt.figure(figsize=(0.1, 0.1)))
    monkeypatch.setattr(F, "encode", lambda fig: (plt.close(fig), png)[1])


def _section(tmp_path, scenario=DesignScenario(), config=None, uvlm=None):  # noqa: B008
    """The section of a synthetic front.nc (and uvlm.nc when ``uvlm`` gives its keywords)."""
    path = write_design_front(tmp_path, scenario)
    config = {"design": {"enabled": True}} if config is None else config
    inputs = {"design": path}
    if uvlm is not None:
        inputs["design_uvlm"] = write_design_uvlm(tmp_path, **uvlm)
    study = load_study(inputs, config, tmp_path, {})
    sec = Section("design", SECTION_TITLES["design"])
    D.build(study, sec)
    return sec, path


def test_an_optimum_at_a_bound_is_not_called_an_optimum(tmp_path, cheap_png):
    sec, _ = _section(tmp_path)
    main = sec.paragraphs[1]
    assert "Most net lift on the self-propelled front: 0.816 gf" in main
    assert "at the bound (the upper bound of voltage): the optimum lies beyond the box" in main
    assert "at the 20.0 deg validity limit of the flapping angle" in main
    assert "not an optimum" in main
    assert "validity limit (small flapping angles)" in sec.paragraphs[0]  # the limit is stated


def test_an_interior_optimum_is_said_to_be_inside(tmp_path, cheap_png):
    sec, _ = _section(tmp_path, DesignScenario(at_bound=False))
    main = sec.paragraphs[1]
    assert "beyond the box" not in main and "not an optimum" not in main
    assert "inside the box and the validity limit" in main


def test_the_least_power_design_has_about_zero_net_lift(tmp_path, cheap_png):
    sec, _ = _section(tmp_path)
    assert "The least-power design (0.600 mW) has about zero net lift" in sec.paragraphs[1]


def test_a_non_robust_pick_is_called_not_robust_with_its_interval(tmp_path, cheap_png):
    sec, _ = _section(tmp_path)
    text = sec.paragraphs[2]
    assert "is not robust: P(net lift > 0 and thrust ≥ 0) = 0.00200" in text
    assert "(95 % Wilson interval 0–0.00700)" in text
    assert "No design of that front is robust" in text


def test_a_robust_pick_is_called_robust(tmp_path, cheap_png):
    sec, _ = _section(tmp_path, DesignScenario(p_success=0.97))
    text = sec.paragraphs[2]
    assert "is robust: P(" in text and "not robust" not in text
    assert "(95 % Wilson interval 0.965–0.975)" in text


def test_negative_power_is_windmilling_and_the_towed_front_sits_on_the_box(tmp_path, cheap_png):
    sec, _ = _section(tmp_path)
    towed = sec.paragraphs[3]
    assert "the flow does work on the wing (windmilling)" in towed
    assert "3 of them have negative input power" in towed  # powers 0.012 t - 0.006, t in [0, 1]
    assert "the length upper bound (6 designs)" in towed and "beyond the box" in towed
    sec, _ = _section(tmp_path / "positive", DesignScenario(negative_power=False))
    assert "windmilling" not in sec.paragraphs[3]


def test_the_species_are_towed_at_their_operating_points(tmp_path, cheap_png):
    sec, _ = _section(tmp_path)
    species = sec.paragraphs[4]
    assert species.count("thrust is negative (drag,") == 3
    assert "towed, not self-propelled" in species
    assert "below the self-propelled front's least power" in species  # the NaN gap


def test_no_uvlm_recheck_is_said(tmp_path, cheap_png):
    sec, _ = _section(tmp_path)
    assert sec.paragraphs[5].startswith("No UVLM recheck was run")


def test_the_uvlm_recheck_is_reported_with_its_ratios_and_thrust_sign(tmp_path, cheap_png):
    sec, _ = _section(tmp_path, uvlm={})
    text = sec.paragraphs[5]
    assert "rechecked the 5 picks of the self-propelled front" in text
    assert "the lift per wing is 0.900 of the strip model's and the input power 0.450" in text
    assert "Its thrust is negative (drag, -0.440 to -0.0400 mN) at every pick" in text
    assert "none of them is self-propelled" in text
    assert "the least power pick does not lift the wings' own weight" in text
    assert "attached-flow bound" not in text
    table = [b for b in sec.blocks if isinstance(b, Table)][-1]
    assert table.id == "design-uvlm" and len(table.rows) == 5


def test_a_separated_pick_is_marked_as_an_attached_flow_bound(tmp_path, cheap_png):
    sec, _ = _section(tmp_path, uvlm={"separated_pick": 1})
    assert (
        "least power: separated in the strip model: the UVLM value is an attached-flow bound, "
        "not a correction" in sec.paragraphs[5]
    )
    table = [b for b in sec.blocks if isinstance(b, Table)][-1]
    assert table.rows[1][-1].text.startswith("separated in the strip model")


def test_table_cells_are_the_files_values(tmp_path, cheap_png):
    sec, path = _section(tmp_path)
    table = next(b for b in sec.blocks if isinstance(b, Table))
    assert len(table.rows) == 9  # 5 picks of the main front, 4 of the towed (no most robust)
    to = {("N", "gf"): 1 / GRAM_FORCE, ("N", "mN"): 1e3, ("W", "mW"): 1e3}
    to |= {("m", "mm"): 1e3, ("m", "µm"): 1e6}
    checked = 0
    with netCDF4.Dataset(path) as nc:
        for row in table.rows:
            for cell in row:
                if cell.source is None:
                    continue
                src = json.loads(cell.source)
                truth = float(nc[src["var"]][src["isel"]["design"]])
                assert cell.value == truth
                scale = to.get((src["units"], src["to"]), 1.0)
                assert float(cell.text) == pytest.approx(truth * scale, rel=5e-3)  # 3 digits
                checked += 1
    assert checked >= 9 * 10
    flags = [row[12].text for row in table.rows]
    assert "windmilling" in flags[6]  # the towed least-power pick: negative power


def test_left_out_when_disabled_or_missing(tmp_path):
    sec, _ = _section(tmp_path, config={"design": {"enabled": False}})
    assert sec.note == "left out: study design is disabled in the config"
    study = load_study({}, {}, tmp_path, {})
    sec = Section("design", "x")
    D.build(study, sec)
    assert sec.note == "left out: input design was not produced by this run"


# --------------------------------------------------------------------------------------------
# the facts
# --------------------------------------------------------------------------------------------


def test_bound_phrase():
    assert facts.bound_phrase({"voltage": 0, "length": 0}) == ""
    assert facts.bound_phrase({"voltage": 1, "clamp_length": -1}) == (
        "at the bound (the upper bound of voltage and the lower bound of clamp length): "
        "the optimum lies beyond the box"
    )


def test_validity_phrase():
    assert facts.validity_phrase(False, 20.0) == ""
    assert facts.validity_phrase(True, 20.0).startswith("at the 20.0 deg validity limit")


@pytest.mark.parametrize(
    ("p", "lower", "upper", "verdict"),
    [
        (0.002, 0.0005, 0.007, "not robust"),
        (0.95, 0.91, 0.97, "robust"),
        (0.6, 0.4, 0.8, "not shown to be robust"),
        (0.92, 0.89, 0.95, "not shown to be robust"),  # lower end under ROBUST_P = 0.9
    ],
)
def test_robustness_verdict(p, lower, upper, verdict):
    phrase = facts.robustness_phrase("x", p, lower, upper, conf_level=0.95, method="wilson")
    assert phrase.split(":")[0] == verdict
    assert "95 % Wilson interval" in phrase


def test_robustness_without_interval_is_not_available():
    phrase = facts.robustness_phrase("x", math.nan, 0, 1, conf_level=0.95)
    assert phrase == "P(x) is not available (no interval)"


def test_about_zero_and_thrust_phrase():
    assert facts.about_zero(5.7e-6, 0.819) and not facts.about_zero(0.0158, 0.819)
    assert facts.thrust_phrase(-0.63, shown="-0.630 mN").startswith("thrust is negative (drag")
    assert facts.thrust_phrase(0.1, shown="0.1 mN").endswith("self-propelled")
    assert facts.thrust_phrase(np.nan, shown="n/a") == "thrust is not available"


def test_no_success_at_all_is_not_at_most_zero(tmp_path, cheap_png):
    sec, _ = _section(tmp_path, DesignScenario(p_success=0.0))
    text = sec.paragraphs[2]
    assert "at most 0 " not in text and "at most 0." not in text
    assert "P(success) is 0 at every design of the front: no draw succeeded" in text


def test_one_uvlm_cycle_is_one_cycle(tmp_path, cheap_png):
    from ipmc.report.sections.design import uvlm_text
    from tests.fixtures.synthetic_design import design_uvlm

    ds = design_uvlm()
    assert "2 cycles)" in uvlm_text(ds)
    ds.attrs["uvlm_n_cycles"] = 1
    assert "1 cycle)" in uvlm_text(ds) and "1 cycles" not in uvlm_text(ds)


def test_the_large_amplitude_counts_are_the_files(tmp_path, cheap_png):
    sec, path = _section(tmp_path)
    with netCDF4.Dataset(path) as nc:  # the file read here without the project's reader
        n_large, n_beyond = int(nc.n_large_amplitude), int(nc.n_beyond_fast_model)
        threshold, reach = float(nc.small_slope_deg), float(nc.fast_limit_deg)
    first = sec.paragraphs[0]
    assert f"{n_large:,} of the {2**21:,} sampled designs" in first
    assert f"{n_beyond:,} of them beyond its reach" in first
    # fmt shows three significant digits
    assert f"exceeds {threshold:.1f} deg" in first and f"above {reach:.1f} deg" in first
    assert "fast large-amplitude model in air" in first
