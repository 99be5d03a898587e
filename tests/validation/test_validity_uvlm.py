"""The strip theory's hd/U bound (ipmc.physics.validity) against the UVLM, on a coarse lattice.

docs/validity.md sec. 4.1: along a line of decreasing speed at fixed voltage (the slender
corner of the design box, 80 x 4 x 0.2 mm, 1 V, 6.5 deg, the motion in air), the strip theory's
inviscid counterpart (``strip_inviscid``, no stall) and the UVLM (``uvlm_performance``) keep the
ratios of their mean lift, flapping thrust increment ``T(1 V) - T(0 V)`` and power at their
small-amplitude values inside the bound, and part by more than the tolerance beyond it. The
small-amplitude references are written out here: the steady lift ratio (0 V) and the ratios of
thrust and power at ``hd/U = 0.05`` and zero pitch (where the steady thrust vanishes).

The lattice is coarse (2 chordwise x 4 spanwise panels, 16 steps per cycle extrapolated with 8,
2 cycles) so that the 12 runs take seconds; the points are chosen so that its error cannot move a
departure across the tolerance (margins at each test, measured on this lattice and at the
defaults by ``benchmarks/validity_strip.py``).
"""

from __future__ import annotations

import math

import pytest

from ipmc.physics import uvlm
from ipmc.physics.aero import AeroParams
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.validity import MAX_PLUNGE_RATIO, TOLERANCE, strip_validity

SLENDER = Wing(length=0.080, width=0.004, thickness=2e-4)
PITCH = math.radians(6.5)
NO_STALL = AeroParams(stall_angle_max=math.inf)  # the UVLM has no stall
COARSE = {"n_chordwise": 2, "n_spanwise": 4, "steps_per_cycle": 16, "n_cycles": 2}
SMALL = 0.05  # hd/U of the small-amplitude reference


def _loads(speed, voltage, pitch, kinematics):
    common = dict(pitch=pitch, speed=speed, voltage=voltage, kinematics=kinematics)
    u = uvlm.uvlm_performance(SLENDER, IPMC(), aero=NO_STALL, **common, **COARSE)
    s = uvlm.strip_inviscid(SLENDER, IPMC(), aero=NO_STALL, **common)
    return u, s


def _departures(speed, kinematics):
    """hd/U, the strip's motion and the departures ratio / reference - 1 of lift, dT, power."""
    u, s = _loads(speed, 1.0, PITCH, kinematics)
    u0, s0 = _loads(speed, 0.0, PITCH, kinematics)
    ratio = 2 * math.pi * float(s.frequency) * float(s.tip_deflection) / speed
    us, ss = _loads(speed, SMALL / ratio, 0.0, kinematics)  # linear in the voltage
    departures = {
        "lift": (u.lift_inviscid / float(s.lift)) / (u0.lift_inviscid / float(s0.lift)) - 1,
        "dT": ((u.thrust_inviscid - u0.thrust_inviscid) / float(s.thrust - s0.thrust))
        / (us.thrust_inviscid / float(ss.thrust))
        - 1,
        "power": (u.power_inviscid / float(s.power)) / (us.power_inviscid / float(ss.power)) - 1,
    }
    return ratio, s, departures


@pytest.mark.slow
@pytest.mark.parametrize(
    ("kinematics", "method", "inside_speed", "outside_speed"),
    [
        # section75: inside at 1 m/s (hd/U 0.13; departures at the defaults 1.0-1.4 %),
        # beyond at 0.35 m/s (hd/U 0.91; the lift departs by 21.8 % at the defaults)
        ("rigid", "section75", 1.0, 0.35),
        # strip: inside at 0.5 m/s (hd/U 0.49; 2.7-4.6 % at the defaults), beyond at 0.25 m/s
        # (hd/U 1.56; 10.6-17.7 %)
        ("elastic", "strip", 0.5, 0.25),
    ],
)
def test_strip_and_uvlm_part_ways_across_the_plunge_ratio_bound(
    kinematics, method, inside_speed, outside_speed
):
    bound = MAX_PLUNGE_RATIO[method]
    for speed, inside in ((inside_speed, True), (outside_speed, False)):
        ratio, strip, dep = _departures(speed, kinematics)
        worst = max(abs(d) for d in dep.values())
        # the module's verdict on the same motion
        verdict = strip_validity(
            SLENDER,
            frequency=strip.frequency,
            speed=speed,
            tip_deflection=strip.tip_deflection,
            method=method,
        )
        assert (ratio <= bound) == inside and bool(verdict.valid) == inside
        # inside: within the tolerance; beyond: past it. The coarse lattice moves these
        # departures by at most 1.9 points from the defaults' (this lattice's values against
        # benchmarks/validity_strip.py's table), against margins to the tolerance of 5.5
        # points or more on this lattice (4.5 % inside, 16.9 % and 21.7 % beyond).
        if inside:
            assert worst < TOLERANCE, (speed, ratio, dep)
        else:
            assert worst > TOLERANCE, (speed, ratio, dep)
