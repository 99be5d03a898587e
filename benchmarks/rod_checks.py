"""Print the checks of the large-amplitude tier that docs/model.md sec. 9 quotes.

Run as ``.venv/bin/python benchmarks/rod_checks.py`` (a few minutes): the rod and the fast
model under a pure moment against the exact elastica; the fast model at small amplitude
against the linear model for the three species; the rod's convergence at Anax's linear
resonance and a small drive (elements, Courant factor, cycles, stiffness/inertia ratios): its
first harmonic of the tip against the finest run, and the resonance shift that its phase
implies (``delta = phase eta / 2``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ipmc.physics import nonlinear, rod
from ipmc.physics.material import IPMC
from ipmc.physics.structure import operating_point
from ipmc.seed import DRAGONFLIES, SPECIES

ANAX = SPECIES["anax_parthenope_julius"]


def statics():
    L = ANAX.length
    for n in (16, 30):
        for theta in (math.pi / 4, math.pi / 2):
            s = rod.rod_static(ANAX, IPMC(), theta / L, rod.RodSettings(n_elements=n))
            ex, ez = L * math.sin(theta) / theta, L * (1 - math.cos(theta)) / theta
            print(f"rod static n={n} theta={math.degrees(theta):.0f} deg: rotation error "
                  f"{s.tip_rotation - theta:+.2e} rad, tip x {(s.tip_position[0] - ex) / L:+.2e} L,"
                  f" z {(s.tip_position[1] - ez) / L:+.2e} L ({s.steps} steps)")  # fmt: skip
    theta = np.array([math.pi / 4, math.pi / 2])
    x, z, r = nonlinear.static_tip(theta)
    print(f"fast static: max errors rotation {np.max(np.abs(r - theta)):.1e}, x "
          f"{np.max(np.abs(x - np.sin(theta) / theta)):.1e}, z "
          f"{np.max(np.abs(z - (1 - np.cos(theta)) / theta)):.1e} (of L)")  # fmt: skip


def small_amplitude():
    m = IPMC()
    for name in DRAGONFLIES:
        w = SPECIES[name]
        v = (
            math.tan(math.radians(0.5))
            * w.length
            / float(operating_point(w, m, 1.0).tip_deflection)
        )
        f, lin = nonlinear.resonance(w, m, v), operating_point(w, m, v)
        phase = np.angle(lin.response.tip_deflection / lin.response.actuation_moment)
        phase += np.angle(m.complex_modulus)
        df = float(f.frequency / lin.frequency) - 1
        print(f"fast vs linear, {name}, 0.5 deg: frequency {df:+.2e},"
              f" |W| {float(f.tip_deflection / lin.tip_deflection) - 1:+.2e}, phase "
              f"{float(f.phase - phase):+.2e} rad")  # fmt: skip


def convergence():
    m = IPMC()
    v = 0.5 / 7.62
    lin = operating_point(ANAX, m, v)
    base = rod.RodSettings()

    def run(**change):
        s = dataclasses.replace(base, **change)
        theta = lin.response.slope(rod.element_centres(ANAX, s))[None, :]
        return rod.rod_response(ANAX, m, float(lin.frequency), v, settings=s,
                                initial=((1,), theta)).tip_deflection  # fmt: skip

    eta = float(m.loss_factor)
    ref = run()
    w_lin = complex(lin.response.tip_deflection)
    print(
        f"rod default (n={base.n_elements}): W / W_linear = {abs(ref / w_lin):.4f}, "
        f"implied resonance shift {np.angle(ref / w_lin) * eta / 2:+.2e}"
    )
    cases = [dict(n_elements=n) for n in (8, 12, 16, 24, 40)]
    cases += [dict(courant=0.35), dict(n_cycles=6), dict(n_cycles=24)]
    cases += [dict(axial_ratio=base.axial_ratio / 2, shear_ratio=base.shear_ratio / 2,
                   rotary_ratio=base.rotary_ratio / 2)]  # fmt: skip
    cases += [dict(rotary_ratio=base.rotary_ratio / 2), dict(shear_ratio=base.shear_ratio / 2)]
    for change in cases:
        w = run(**change)
        print(
            f"rod {change}: |W - W_default| / |W| = {abs(w - ref) / abs(ref):.2e}, "
            f"resonance shift against the default {np.angle(w / ref) * eta / 2:+.2e}, "
            f"against linear {np.angle(w / w_lin) * eta / 2:+.2e}"
        )


if __name__ == "__main__":
    statics()
    small_amplitude()
    convergence()
