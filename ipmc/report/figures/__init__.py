"""Figures of the study report (matplotlib, Agg backend), returned as inline PNG data URIs.

One module per report section that draws (:mod:`.reproduction`, :mod:`.comparison`,
:mod:`.sensitivity`, :mod:`.surrogate`, :mod:`.fidelity`, :mod:`.calibration`, :mod:`.design`,
:mod:`.validity`) and :mod:`.common`, what they share: the species' colours and labels, the
axes' unit labels, the frame, the PNG encoding (:func:`encode`) and the line and parity-panel
helpers. The sections use the names below, from the package (``from ipmc.report import
figures as F``; ``F.encode``).
"""

from ipmc.report.figures.calibration import residual_bars
from ipmc.report.figures.common import (
    DPI,
    PALETTE,
    SPECIES_COLOURS,
    FigureImage,
    encode,
    grouped_lines,
    placeholder,
    species_colour,
    species_label,
    species_lines,
)
from ipmc.report.figures.comparison import bands
from ipmc.report.figures.design import design_fronts, verified_front
from ipmc.report.figures.fidelity import fidelity_discrepancy, fidelity_parity
from ipmc.report.figures.reproduction import energy_budget, mode_shapes
from ipmc.report.figures.sensitivity import heatmaps, morris, sobol_bars
from ipmc.report.figures.surrogate import parity_grid, pit_histograms, refinement
from ipmc.report.figures.validity import beam_error_curves

__all__ = [
    "DPI",
    "PALETTE",
    "SPECIES_COLOURS",
    "FigureImage",
    "bands",
    "beam_error_curves",
    "design_fronts",
    "encode",
    "energy_budget",
    "fidelity_discrepancy",
    "fidelity_parity",
    "grouped_lines",
    "heatmaps",
    "mode_shapes",
    "morris",
    "parity_grid",
    "pit_histograms",
    "placeholder",
    "refinement",
    "residual_bars",
    "sobol_bars",
    "species_colour",
    "species_label",
    "species_lines",
    "verified_front",
]
