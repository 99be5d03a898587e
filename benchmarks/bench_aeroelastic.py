"""Benchmark and measurement: the two-way aeroelastic coupling (docs/model.md sec. 3.8).

Run as ``.venv/bin/python benchmarks/bench_aeroelastic.py [--points N]
[--part speed|table|species]``.
BLAS is pinned to one thread (set before numpy is imported).

- ``speed``: N design points (default 1e5) drawn uniformly (seed 1) over the design box of
  ``config/config.yaml`` (``design.bounds``), one call each of: the phase resonance alone,
  the coupled solve's linear part (``nonlinear=False``), the whole coupled operating point, and
  ``performance`` with ``method="section75"`` in air and in vacuo; points/s on one core (wall
  clock, and in brackets per second of the process's CPU time: the machine is shared, and the
  CPU time is what the other jobs' load does not stretch), the fraction of points with a
  separated station, their iterations, and the points that did not converge, by status
  (``ipmc.physics.aeroelastic_newton.STATUS``) and by the distance of their mean angle of
  attack ``a_0`` from the stall angle. Target (the coupled section75 solve): >= 5e4
  points per second of CPU time on one core.
- ``table``: the accuracy of the table of a separated point's describing function
  (``ipmc.physics.aeroelastic_table``) against the rule it tabulates
  (``ipmc.physics.aeroelastic_describing.gain``), on N/30 points of the design box at their
  coupled phase resonance, at 12 amplitudes each up to the cap (6 uniform in the crossing's
  variable ``v``, 6 uniform in ``A``): the largest, 99th-percentile and median error relative
  to ``|Z| + |D|``, overall and without the points whose mean angle lies within 0.05 deg of
  the stall angle.
- ``species``: the three species at 1 V and 6.5 deg at 1, 3 and 5.1 m/s: the flapping angle
  and frequency in vacuo (the seed's procedure) and in air, the air's power against the
  material's (one-way, as the seed computes it, and coupled), and the thrust (section75).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import yaml  # noqa: E402

from ipmc.physics.aero import AeroParams  # noqa: E402
from ipmc.physics.aeroelastic import coupled_operating_point, phase_resonance  # noqa: E402
from ipmc.physics.aeroelastic_model import _impedance  # noqa: E402
from ipmc.physics.aeroelastic_newton import STATUS  # noqa: E402
from ipmc.physics.geometry import Wing  # noqa: E402
from ipmc.physics.material import IPMC  # noqa: E402
from ipmc.physics.wing import performance  # noqa: E402
from ipmc.seed import DRAGONFLIES, SPECIES  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / "config" / "config.yaml"
TARGET = 5e4  # coupled section75 design points/s on one core


def box_sample(points: int, seed: int = 1):
    """``points`` design points uniform over the design box of the default config."""
    bounds = yaml.safe_load(CONFIG.read_text())["design"]["bounds"]
    rng = np.random.default_rng(seed)

    def draw(name):
        return rng.uniform(bounds[name]["min"], bounds[name]["max"], points)

    wing = Wing(length=draw("length"), width=draw("width"), thickness=draw("thickness"))
    return wing, draw("voltage"), np.radians(draw("pitch")), draw("speed")


def _timed(fn):
    start, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return out, (time.perf_counter() - start, time.process_time() - cpu)


def speed(points: int) -> None:
    wing, voltage, pitch, speed_ = box_sample(points)
    material = IPMC()
    kwargs = dict(speed=speed_, pitch=pitch)
    phase_resonance(Wing(length=0.05, width=0.01, thickness=3e-4), material, speed=3.0, pitch=0.1)
    _, t_res = _timed(lambda: phase_resonance(wing, material, **kwargs))
    _, t_lin = _timed(
        lambda: coupled_operating_point(wing, material, voltage=voltage, nonlinear=False, **kwargs)
    )
    (resp, found), t_full = _timed(
        lambda: coupled_operating_point(wing, material, voltage=voltage, **kwargs)
    )
    perf, t_perf = _timed(lambda: performance(wing, material, voltage=voltage, **kwargs))
    _, t_vac = _timed(
        lambda: performance(wing, material, voltage=voltage, coupling="none", **kwargs)
    )
    separated = perf.attached_fraction < 1.0
    print(f"design box of {CONFIG.name}, {points} points (uniform, seed 1), one core:")
    for label, (wall, cpu) in (
        ("phase resonance", t_res),
        ("coupled solve, linear part", t_lin),
        ("coupled solve (operating point)", t_full),
        ("performance section75 in air", t_perf),
        ("performance section75 in vacuo", t_vac),
    ):
        print(f"  {label:34s} {points / wall:10.3g} points/s (cpu {points / cpu:.3g})")
    # the target is per second of this process's CPU time (the machine is shared: the other
    # jobs' load stretches the wall clock, not the CPU time), as in bench_aero.py
    rate = points / t_perf[1]
    verdict = "meets" if rate >= TARGET else "BELOW TARGET"
    print(
        f"  coupled section75 {rate:.3g} points per CPU second ({points / t_perf[0]:.3g} "
        f"points/s wall): {verdict} ({TARGET:.0e})"
    )
    print(
        f"  resonance found {found.mean():.4f}; separated over part of the cycle "
        f"{separated.mean():.4f}; iterations mean {resp.iterations.mean():.2f} "
        f"(attached {resp.iterations[~separated].mean():.2f}, separated "
        f"{resp.iterations[separated].mean():.2f}); not converged "
        f"{(~resp.converged).mean():.4f} of the points"
    )
    _failures(resp, wing, pitch, speed_)


def _failures(resp, wing, pitch, speed_):
    """The points that did not converge by status and by ``|a_0 - stall angle|``."""
    names = {code: name for name, code in STATUS.items()}
    failed = ~resp.converged
    counts = ", ".join(
        f"{names[code]} {int(np.sum(resp.status == code))}"
        for code in sorted(names)
        if code and np.any(resp.status == code)
    )
    print(f"  not converged {int(failed.sum())} ({counts or 'none'})", end="")
    if failed.any():
        aspect = 2.0 * np.asarray(wing.length) / np.asarray(wing.width)
        _, factors = _impedance(resp.frequency, speed_, wing.width, aspect, pitch, AeroParams())
        distance = np.degrees(np.abs(factors[2] - AeroParams().stall_angle_max))
        near = distance[failed] <= 1.5
        print(
            f"; |a_0 - stall| of those: max {distance[failed].max():.3f} deg, within 1.5 deg: "
            f"{int(near.sum())} (of {int(np.sum(distance <= 1.5))} points there)"
        )
    else:
        print()


def table(points: int) -> None:
    from ipmc.physics import aeroelastic_balance as balance
    from ipmc.physics import aeroelastic_describing as describing
    from ipmc.physics import aeroelastic_table as tables
    from ipmc.physics.aeroelastic_model import BalanceSettings
    from ipmc.physics.ritz import ritz_basis

    n = max(1, points // 30)
    wing, _, pitch, speed_ = box_sample(n, seed=2)
    frequency, _ = phase_resonance(wing, IPMC(), speed=speed_, pitch=pitch)
    chord, aspect = np.asarray(wing.width), 2.0 * np.asarray(wing.length) / np.asarray(wing.width)
    aero = AeroParams()
    z, factors = _impedance(frequency, speed_, chord, aspect, pitch, aero)
    flow = balance.Flow(speed=speed_, chord=chord, pitch=pitch, aspect_ratio=aspect)
    settings = BalanceSettings()
    context = balance._Context(
        ritz_basis(6), settings, flow, z, factors, aero, {}, 2 * math.pi * frequency
    ).subset(np.arange(n), balance._TABLE_SERIES_TERMS, balance._TABLE_SERIES_RADIUS)
    cap = 0.5 * math.pi
    built = tables.build_table(context, cap, settings.n_table)
    rng = np.random.default_rng(3)
    k = np.maximum(np.abs(context.stall_max - context.a_0), 1e-6)
    v_cap = np.arcsinh(np.sqrt(np.maximum(cap / k - 1.0, 0.0)))
    in_v = k[:, None] * np.cosh(rng.uniform(0.0, 1.0, (n, 6)) * v_cap[:, None]) ** 2
    amplitude = np.minimum(np.concatenate([in_v, rng.uniform(0.0, cap, (n, 6))], 1), cap)
    rows = np.arange(n)
    value, _, _ = tables.table_gain(context, built, rows, amplitude)
    exact = describing.gain(context, np.repeat(rows, 12), amplitude.ravel()).reshape(n, 12)
    error = np.max(np.abs(value - exact) / (np.abs(z)[:, None] + np.abs(exact)), axis=1)
    near = np.degrees(np.abs(context.a_0 - context.stall_max)) < 0.05
    print(
        f"table of the separated gain, {n} points of the design box (seed 2), 12 amplitudes "
        f"each up to {math.degrees(cap):.0f} deg, n_table = {settings.n_table}: error / (|Z| + "
        f"|D|) max {error.max():.2g}, 99 % {np.percentile(error, 99):.2g}, median "
        f"{np.median(error):.2g}; without the {int(near.sum())} points within 0.05 deg of the "
        f"stall angle: max {error[~near].max():.2g}"
    )


def species() -> None:
    material = IPMC()
    pitch = math.radians(6.5)
    speeds = np.array([1.0, 3.0, 5.1])
    print("1 V, pitch 6.5 deg, section75 (strip for the powers), in vacuo | in air:")
    print(
        "species     U[m/s] angle vac  air [deg] ratio  f vac  air [Hz]  P_air/P_mat one-way"
        "  coupled  thrust vac  air [mN]"
    )
    for name in DRAGONFLIES:
        wing = SPECIES[name]
        vac = performance(wing, material, pitch=pitch, speed=speeds, coupling="none")
        air = performance(wing, material, pitch=pitch, speed=speeds)
        strip_vac = performance(
            wing, material, pitch=pitch, speed=speeds, coupling="none", method="strip"
        )
        strip_air = performance(wing, material, pitch=pitch, speed=speeds, method="strip")
        for i, u in enumerate(speeds):
            print(
                f"{name[:10]:10s} {u:6.1f} {math.degrees(vac.flapping_angle[i]):9.3f}"
                f" {math.degrees(air.flapping_angle[i]):7.3f} {air.flapping_angle[i] / vac.flapping_angle[i]:6.3f}"  # noqa: E501
                f" {vac.frequency[i]:6.3f} {air.frequency[i]:6.3f}"
                f" {strip_vac.power[i] / strip_vac.power_structural[i]:14.2f}"
                f" {strip_air.power[i] / strip_air.power_structural[i]:12.2f}"
                f" {vac.thrust[i] * 1e3:11.4f} {air.thrust[i] * 1e3:8.4f}"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=100_000)
    parser.add_argument("--part", choices=("speed", "table", "species", "all"), default="all")
    args = parser.parse_args()
    if args.part in ("species", "all"):
        species()
    if args.part in ("speed", "all"):
        speed(args.points)
    if args.part in ("table", "all"):
        table(args.points)


if __name__ == "__main__":
    main()
