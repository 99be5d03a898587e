"""Benchmark: GP surrogate fit and prediction against the solver they replace.

Run as ``.venv/bin/python benchmarks/bench_surrogate.py [--train 512] [--predict 100000]``.
One core (BLAS threads pinned before numpy is imported). For one species (default Aeshna) and
the 10 inputs of a monte-carlo study plus the operating point (7 material/geometry multipliers,
the leading-edge suction efficiency, voltage, speed; pitch fixed at 6.5 deg), it

1. runs the real solver (``ipmc.physics.wing.performance``, ``section75``) on a Latin-hypercube
training
   set (default 512 points) and test set (256 points);
2. fits one surrogate per target (lift, thrust, net lift of a pair, power, operating frequency,
   flapping angle, tip deflection) with the library defaults, timing each fit, and audits it on
   the test set (R^2, 90 % coverage, trusted);
3. times the surrogate's prediction (mean and std) on 1e5 points, and the solver on the same
   1e5 points (CPU time of the process, one thread): ``section75`` and ``strip`` (one vectorised
   call each; the suction efficiency held at its nominal value, because ``AeroParams`` takes
   scalars only) and the structure alone
   (``structure.operating_point``, all that frequency, flapping angle and tip deflection need);
   plus the cost of one solver call per point, which is what a design that varies an
   aerodynamic parameter continuously costs today.

Targets (issue #6): fit < 60 s for 512 x 10, prediction of 1e5 points < 2 s. A surrogate is
worth it for a target when its prediction is faster than the solver for that target.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from ipmc.analysis import surrogate as sur  # noqa: E402
from ipmc.physics import structure  # noqa: E402
from ipmc.physics.aero import AeroParams  # noqa: E402
from ipmc.physics.geometry import Wing  # noqa: E402
from ipmc.physics.material import IPMC  # noqa: E402
from ipmc.physics.wing import performance  # noqa: E402
from ipmc.seed import SPECIES  # noqa: E402
from ipmc.stages.surrogate import STUDY_TARGETS  # noqa: E402
from ipmc.study.design import marginal, unit_design  # noqa: E402

PITCH = math.radians(6.5)  # the seed's cruise pitch [rad]

# The monte_carlo study's uncertain inputs (config/config.yaml): relative multipliers of the
# nominal values, except the suction efficiency (absolute). The surrogate's box is the central
# 99.8 % of each marginal (0.1 % and 99.9 % quantiles).
DISTRIBUTIONS = {
    "youngs_modulus": {"distribution": "lognormal", "mean": 1.0, "cov": 0.10},
    "strain_scale": {"distribution": "lognormal", "mean": 1.0, "cov": 0.20},
    "loss_factor": {"distribution": "lognormal", "mean": 1.0, "cov": 0.20},
    "density": {"distribution": "normal", "mean": 1.0, "cov": 0.03},
    "thickness": {"distribution": "normal", "mean": 1.0, "cov": 0.05},
    "length": {"distribution": "normal", "mean": 1.0, "cov": 0.01},
    "width": {"distribution": "normal", "mean": 1.0, "cov": 0.01},
    "suction_efficiency": {"distribution": "uniform", "lower": 0.5, "upper": 1.0},
}
OPERATING = {"voltage": (1.0, 7.0), "speed": (2.0, 8.0)}  # [V], [m/s]
TARGETS = STUDY_TARGETS
STRUCTURE_TARGETS = ("frequency", "flapping_angle", "tip_deflection")
LINEAR = ("thrust", "net_lift_pair")  # negative somewhere: natural units; the rest: log if > 0


def bounds() -> dict[str, tuple[float, float]]:
    box = {
        k: tuple(float(v) for v in marginal(d).ppf([1e-3, 1 - 1e-3]))
        for k, d in DISTRIBUTIONS.items()
    }
    return {**box, **OPERATING}


def design(n: int, seed: int, box) -> dict[str, np.ndarray]:
    u = unit_design("lhs", n, len(box), seed)
    return {k: lo + u[:, j] * (hi - lo) for j, (k, (lo, hi)) in enumerate(box.items())}


def wing_and_material(points, species):
    w = SPECIES[species]
    wing = Wing(
        length=w.length * points["length"],
        width=w.width * points["width"],
        thickness=w.thickness * points["thickness"],
    )
    nominal = IPMC()
    material = IPMC(
        youngs_modulus=nominal.youngs_modulus * points["youngs_modulus"],
        strain_scale=nominal.strain_scale * points["strain_scale"],
        loss_factor=nominal.loss_factor * points["loss_factor"],
        density=nominal.density * points["density"],
    )
    return wing, material


def solve(points, species, method="section75", per_point_aero=True):
    """Solver outputs for every target; one call per point when the suction efficiency varies."""
    wing, material = wing_and_material(points, species)
    n = len(points["voltage"])
    if not per_point_aero:
        p = performance(
            wing,
            material,
            pitch=PITCH,
            speed=points["speed"],
            voltage=points["voltage"],
            method=method,
        )
        return {t: np.asarray(getattr(p, t)) for t in TARGETS}
    out = {t: np.empty(n) for t in TARGETS}
    for i in range(n):
        p = performance(
            Wing(length=wing.length[i], width=wing.width[i], thickness=wing.thickness[i]),
            IPMC(
                **{
                    k: getattr(material, k)[i]
                    for k in ("youngs_modulus", "strain_scale", "loss_factor", "density")
                }
            ),
            pitch=PITCH,
            speed=points["speed"][i],
            voltage=points["voltage"][i],
            method=method,
            aero=AeroParams(suction_efficiency=float(points["suction_efficiency"][i])),
        )
        for t in TARGETS:
            out[t][i] = getattr(p, t)
    return out


def timed(f, *args, **kwargs):
    """Result and CPU time of this process [s] (one thread: the work, whatever else runs on the
    machine; wall-clock time on a shared machine is longer)."""
    t0 = time.process_time()
    out = f(*args, **kwargs)
    return out, time.process_time() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--species", default="aeshna_multicolor", choices=sorted(SPECIES))
    parser.add_argument("--train", type=int, default=512)
    parser.add_argument("--test", type=int, default=256)
    parser.add_argument("--predict", type=int, default=100_000)
    parser.add_argument("--restarts", type=int, default=5)
    parser.add_argument("--nu", type=float, default=2.5)
    parser.add_argument("--targets", nargs="+", default=list(TARGETS), choices=TARGETS)
    parser.add_argument(
        "--per-point-calls",
        type=int,
        default=200,
        help="solver calls timed one point at a time (extrapolated)",
    )
    parser.add_argument("--json", help="also write the results to this JSON file")
    args = parser.parse_args()

    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # pragma: no cover
        pass

    box = bounds()
    train, test = design(args.train, 1, box), design(args.test, 2, box)
    y_train, t_train = timed(solve, train, args.species)
    y_test, _ = timed(solve, test, args.species)
    print(
        f"{args.species}: {len(box)} inputs, {args.train} training / {args.test} test points "
        f"(solver, one call per point: {t_train:.1f} s for the training set)"
    )

    big = design(args.predict, 3, box)
    solver = {}
    _, solver["section75"] = timed(solve, big, args.species, "section75", per_point_aero=False)
    _, solver["strip"] = timed(solve, big, args.species, "strip", per_point_aero=False)
    wing, material = wing_and_material(big, args.species)
    _, solver["structure"] = timed(structure.operating_point, wing, material, big["voltage"])
    few = {k: v[: args.per_point_calls] for k, v in big.items()}
    _, t_few = timed(solve, few, args.species)
    solver["section75_per_point_aero"] = t_few * args.predict / args.per_point_calls

    rows = []
    for target in args.targets:
        s, t_fit = timed(
            sur.fit,
            train,
            y_train[target],
            name=target,
            bounds=box,
            nu=args.nu,
            n_restarts=args.restarts,
            log_target=False if target in LINEAR else None,
        )
        report = sur.audit(s, test, y_test[target])
        _, t_pred = timed(sur.predict, s, big)
        own = solver["structure"] if target in STRUCTURE_TARGETS else solver["section75"]
        rows.append(
            {
                "target": target,
                "fit_s": t_fit,
                "predict_s": t_pred,
                "r2": report["r2"],
                "coverage_90": report["coverage"]["0.9"],
                "trusted": report["trusted"],
                "speedup_vs_solver": own / t_pred,
                "speedup_vs_strip": solver["strip"] / t_pred,
                "speedup_vs_per_point_aero": solver["section75_per_point_aero"] / t_pred,
                "variance_scale": s.variance_scale,
                "at_upper_bound": s.at_bound()["length_scale_at_upper_bound"],
            }
        )

    n = f"{args.predict:.0e}"
    print(
        f"\nsolver on {n} points, one core: section75 {solver['section75']:.2f} s, strip "
        f"{solver['strip']:.2f} s, structure alone {solver['structure']:.2f} s; one call per "
        f"point (varying aero) {solver['section75_per_point_aero']:.0f} s (extrapolated)"
    )
    print(
        f"\n{'target':15s} {'fit [s]':>8s} {'pred [s]':>9s} {'R2':>9s} {'cov90':>6s} "
        f"{'trusted':>7s} {'x solver':>9s} {'x strip':>8s} {'x per-pt':>9s}"
    )
    for r in rows:
        print(
            f"{r['target']:15s} {r['fit_s']:8.1f} {r['predict_s']:9.2f} {r['r2']:9.6f} "
            f"{r['coverage_90']:6.3f} {r['trusted']!s:>7s} {r['speedup_vs_solver']:9.1f} "
            f"{r['speedup_vs_strip']:8.1f} {r['speedup_vs_per_point_aero']:9.0f}"
        )
    print(
        "\n'x solver': solver time for that target (section75; structure alone for frequency, "
        "flapping angle, tip deflection) over the surrogate's; > 1: the surrogate is faster. "
        "The solver returns all targets in one call; the surrogates predict one target each."
    )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"args": vars(args), "solver_s": solver, "targets": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
