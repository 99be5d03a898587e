"""Draw the README's figure, ``docs/figures/overview.png``: what ``ipmc`` computes.

Run as ``.venv/bin/python docs/figures/make_overview.py [--output PATH]`` (a few seconds, one
core). Straight from the physics API, with the project's defaults and the seed's three wings
(:data:`ipmc.seed.SPECIES`), no study needed:

- left: the tip deflection against the drive frequency at 1 V
  (:func:`ipmc.physics.structure.frequency_response`, model.md sec. 1), with each wing's
  operating point (:func:`ipmc.physics.structure.operating_point`, sec. 1.9);
- right: the mean lift of one wing, in gram-force, against the flight speed at 1 V and
  6.5 deg pitch, flapping at that operating point (:func:`ipmc.physics.wing.performance`, the
  seed's 75 %-span section and the elastic strips, secs 2-3, within 1e-4 of each other here, so
  the dashed curves lie on the solid ones), beside the wing's weight.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ipmc.physics.material import IPMC
from ipmc.physics.structure import frequency_response, operating_point
from ipmc.physics.units import GRAM_FORCE, STANDARD_GRAVITY
from ipmc.physics.wing import performance
from ipmc.seed import DRAGONFLIES, SPECIES

OUTPUT = Path(__file__).with_name("overview.png")
FREQUENCY = np.linspace(1.0, 30.0, 600)  # [Hz]
SPEED = np.linspace(1.0, 10.0, 46)  # [m/s]
PITCH = math.radians(6.5)  # [rad], the seed's pitch
LABELS = {name: name.replace("_", " ").capitalize() for name in DRAGONFLIES}


def draw(output: Path) -> Path:
    """Compute both panels and write the figure to ``output`` (PNG) [returns the path]."""
    material = IPMC()
    fig, (left, right) = plt.subplots(1, 2, figsize=(9.0, 3.6), constrained_layout=True)
    for name, color in zip(DRAGONFLIES, ("C0", "C1", "C2"), strict=True):
        wing = SPECIES[name]
        response = frequency_response(wing, material, FREQUENCY, voltage=1.0)
        peak = operating_point(wing, material, voltage=1.0)
        left.plot(FREQUENCY, 1e3 * np.abs(response.tip_deflection), color=color, label=LABELS[name])
        left.plot(float(peak.frequency), 1e3 * float(np.abs(peak.tip_deflection)), "o", color=color)
        for method, style in (("section75", "-"), ("strip", "--")):
            result = performance(wing, material, pitch=PITCH, speed=SPEED, method=method)
            right.plot(SPEED, result.lift / GRAM_FORCE, style, color=color)
        weight = float(np.asarray(result.wing_mass).flat[0]) * STANDARD_GRAVITY / GRAM_FORCE
        right.axhline(weight, color=color, lw=0.8, ls=":")
    left.set(xlabel="drive frequency [Hz]", ylabel="tip deflection at 1 V [mm]", yscale="log")
    left.set_title("structure: response, operating point (dot)", fontsize=9)
    left.legend(fontsize=8)
    right.set(xlabel="flight speed [m/s]", ylabel="mean lift of one wing [gf]")
    right.set_title(
        "1 V, 6.5 deg: section75 (solid), strip (dashed, on it); weight (dotted)", fontsize=9
    )
    fig.savefig(output, dpi=110)
    plt.close(fig)
    return output


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=OUTPUT)
    args = parser.parse_args(argv)
    print(f"wrote {draw(args.output)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
