"""ipmc.physics.geometry: the Wing dataclass and the seed's species table."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ipmc.physics.geometry import Wing
from ipmc.seed import SPECIES


def test_wing_stores_si_fields_and_derived_lengths():
    wing = Wing(length=0.04, width=0.01, thickness=3e-4, clamp_length=5e-3)
    assert wing.total_length == pytest.approx(0.045)
    assert wing.planform_area == pytest.approx(4e-4)
    assert isinstance(wing.length, float)
    assert wing.shape == ()


def test_wing_is_frozen():
    wing = Wing(0.04, 0.01, 3e-4)
    with pytest.raises(dataclasses.FrozenInstanceError):
        wing.length = 1.0


def test_array_fields_are_read_only_copies_and_broadcast():
    lengths = np.array([0.03, 0.04, 0.05])
    wing = Wing(length=lengths, width=np.array([[0.01], [0.02]]), thickness=3e-4)
    lengths[0] = 99.0
    assert wing.length[0] == 0.03
    assert not wing.length.flags.writeable
    assert wing.shape == (2, 3)


def test_incompatible_array_fields_are_rejected():
    with pytest.raises(ValueError, match=r"Wing\.length \(3,\).*Wing\.width \(2,\)"):
        Wing(length=np.ones(3), width=np.ones(2), thickness=3e-4)


@pytest.mark.parametrize("field", ["length", "width", "thickness"])
@pytest.mark.parametrize("bad", [0.0, -1e-3, np.nan, np.inf])
def test_non_positive_dimensions_are_rejected(field, bad):
    kwargs = {"length": 0.04, "width": 0.01, "thickness": 3e-4, field: bad}
    with pytest.raises(
        ValueError, match=rf"Wing\.{field} must be finite and > 0, got .*\(0, inf\)"
    ):
        Wing(**kwargs)


def test_negative_clamp_length_is_rejected_with_value():
    with pytest.raises(
        ValueError, match=r"Wing\.clamp_length must be finite and >= 0, got -0\.001 m"
    ):
        Wing(0.04, 0.01, 3e-4, clamp_length=-1e-3)


def test_bad_array_entry_is_reported():
    with pytest.raises(ValueError, match=r"Wing\.length .* got -2\.0 \(one of 1 bad entries\)"):
        Wing(length=np.array([0.04, -2.0]), width=0.01, thickness=3e-4)


def test_species_table_is_the_seed_table():
    # seed Table 1 (lengths x widths) and sec. 4 (0.3 mm thickness; 38 x 3 mm beam)
    expected = {
        "aeshna_multicolor": (40e-3, 10e-3),
        "anax_parthenope_julius": (53e-3, 12e-3),
        "sympetrum_frequens": (67e-3, 6.6e-3),
        "validation_beam": (38e-3, 3e-3),
    }
    assert set(SPECIES) == set(expected)
    for name, (length, width) in expected.items():
        wing = SPECIES[name]
        assert (wing.length, wing.width, wing.thickness, wing.clamp_length) == pytest.approx(
            (length, width, 0.3e-3, 0.0), rel=1e-12
        )


def test_species_table_is_read_only():
    with pytest.raises(TypeError):
        SPECIES["new"] = Wing(0.01, 0.01, 0.001)
