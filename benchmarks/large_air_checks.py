"""The checks of the in-air fast large-amplitude model, printed (docs/model.md sec. 9.8).

Run as ``.venv/bin/python benchmarks/large_air_checks.py [--points N]`` (BLAS on one thread).
Prints, for the three species: (a) the fast model against the coupled model of
``ipmc.physics.aeroelastic`` at small amplitude (0.3 V, 3 m/s, pitch 6.5 deg); (b) with the air
density at 1e-9 of the air's, against the in-vacuo elastica's amplitude peak
(``ipmc.physics.nonlinear.resonance``) at linear flapping angles of 10, 30 and 45 deg, with the
linear beam's own peak-to-phase-resonance gap taken out; the backbone ratios' dependence on the
loss factor; and, on N designs drawn uniformly (seed 0) from the design box of
``config/config.yaml``, how the fast model's flapping angle compares with the linear beam's
on the designs the search re-evaluates (linear angle above the small-slope threshold, inside
the strip theory's domain, converged). The tests assert the tolerances
(``tests/validation/test_nonlinear_air_references.py``).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import math  # noqa: E402

import numpy as np  # noqa: E402

from ipmc.analysis.design_search import space as sp  # noqa: E402
from ipmc.physics import nonlinear  # noqa: E402
from ipmc.physics.aero import AeroParams  # noqa: E402
from ipmc.physics.aeroelastic import coupled_operating_point  # noqa: E402
from ipmc.physics.material import IPMC  # noqa: E402
from ipmc.physics.nonlinear_air import air_resonance, elastica_backbone  # noqa: E402
from ipmc.physics.structure import (  # noqa: E402
    frequency_response,
    natural_frequencies,
    operating_point,
)
from ipmc.seed import DRAGONFLIES, SPECIES  # noqa: E402
from ipmc.study.config.design_search import structure_limits  # noqa: E402

MATERIAL = IPMC()
PITCH = math.radians(6.5)


def small_amplitude() -> None:
    print("(a) small amplitude (0.3 V, 3 m/s): fast / coupled - 1")
    for name in DRAGONFLIES:
        wing = SPECIES[name]
        ref, _ = coupled_operating_point(wing, MATERIAL, speed=3.0, pitch=PITCH, voltage=0.3)
        fast = air_resonance(wing, MATERIAL, speed=3.0, pitch=PITCH, voltage=0.3)
        print(
            f"  {name}: |W_1| {float(fast.first_harmonic / np.abs(ref.tip_deflection)) - 1:+.2e}"
            f", frequency {float(fast.frequency / ref.frequency) - 1:+.2e}, "
            f"{int(fast.iterations)} iterations"
        )


def vacuum() -> None:
    print("(b) air density 1e-9 of the air's against the elastica's peak, the linear gap out")
    for name in DRAGONFLIES:
        wing = SPECIES[name]
        op = operating_point(wing, MATERIAL, 1.0)
        f_1 = natural_frequencies(wing, MATERIAL, 1)[..., 0]
        gap_f = float(f_1 / op.frequency) - 1.0
        gap_w = float(np.abs(frequency_response(wing, MATERIAL, f_1, 1.0).tip_deflection))
        gap_w = gap_w / float(op.tip_deflection) - 1.0
        parts = []
        for degrees in (10.0, 30.0, 45.0):
            v = math.tan(math.radians(degrees)) * wing.length / float(op.tip_deflection)
            ref = nonlinear.resonance(wing, MATERIAL, v)
            fast = air_resonance(
                wing, MATERIAL, speed=3.0, pitch=0.0, voltage=v,
                aero=AeroParams(air_density=1.225e-9),
            )  # fmt: skip
            df = float(fast.frequency / ref.frequency) - 1.0 - gap_f
            dw = float(fast.tip_deflection / ref.tip_deflection) - 1.0 - gap_w
            parts.append(f"{degrees:.0f} deg: frequency {df:+.1e}, |W| {dw:+.1e}")
        print(f"  {name} (gap {gap_f:+.2e}, {gap_w:+.2e}): " + "; ".join(parts))


def loss_factor() -> None:
    print("backbone ratios (beta, zeta) at a = 0.5 and 0.9 against the loss factor:")
    for eta in (0.02, 0.045, 0.09):
        b = elastica_backbone(eta)
        beta, zeta, _ = b.at(np.array([0.5, 0.9]))
        print(f"  eta {eta}: beta {beta[0]:.5f} {beta[1]:.5f}, zeta {zeta[0]:.5f} {zeta[1]:.5f}")


def box(n: int) -> None:
    limits = structure_limits()
    space = sp.design_space({"clamp_length": (0.0, 0.0)})
    large = sp.design_space(
        {"clamp_length": (0.0, 0.0)},
        structure="large_amplitude",
        small_slope_limit=math.radians(limits["small_slope_deg"]),
        fast_limit=math.radians(limits["fast_limit_deg"]),
    )
    values = space.from_unit(np.random.default_rng(0).random((n, len(space.names))))
    ref, out = sp.evaluate(space, values), sp.evaluate(large, values)
    redo = out["structure"] == 1
    ok = redo & np.isfinite(out["flapping_angle"])
    ratio = out["flapping_angle"][ok] / ref["flapping_angle"][ok] - 1.0
    q = np.percentile(ratio, [0, 5, 50, 95, 100])
    print(
        f"design box, {n} designs: {int(redo.sum())} re-evaluated, {int(ok.sum())} with a "
        f"fast-model result; flapping angle fast / linear - 1: min {q[0]:+.3f}, 5 % "
        f"{q[1]:+.3f}, median {q[2]:+.3f}, 95 % {q[3]:+.3f}, max {q[4]:+.3f}; "
        f"{int(np.sum(ratio < -0.10))} below -0.10, {int(np.sum(ratio > 0))} above 0"
    )
    sep = ref["attached_fraction"][ok] < 1.0
    print(
        f"  of them separated in part of the cycle {int(sep.sum())}; median ratio there "
        f"{np.median(ratio[sep]):+.3f}, attached {np.median(ratio[~sep]):+.3f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=8192)
    args = parser.parse_args()
    small_amplitude()
    vacuum()
    loss_factor()
    box(args.points)


if __name__ == "__main__":
    main()
