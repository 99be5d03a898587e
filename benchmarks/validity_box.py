"""Measurement: where the design box's points sit against the models' validity, in air.

Run as ``.venv/bin/python benchmarks/validity_box.py [--points N]`` (default 20000; BLAS on one
thread). N design points drawn uniformly (seed 1) over the design box of
``config/config.yaml`` (``benchmarks/bench_aeroelastic.py``'s sample), each solved with the
coupled motion (``performance``, section75, the defaults). Prints the fraction whose coupled
solve converged, the fraction inside the strip theory's validity domain
(:func:`ipmc.physics.validity.strip_validity`), the fraction whose flapping angle exceeds the
linear beam's measured limit (``ipmc/data/validity_limit.json``) and of those inside the strip
domain, the largest flapping angle inside it, and how many points inside it have a positive
thrust, and a positive thrust with a positive net lift of the pair.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_aeroelastic import box_sample  # noqa: E402

from ipmc.physics.material import IPMC  # noqa: E402
from ipmc.physics.validity import strip_validity  # noqa: E402
from ipmc.physics.wing import performance  # noqa: E402
from ipmc.study.config.design_search import measured_flapping_limit  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=20000)
    args = parser.parse_args()
    wing, voltage, pitch, speed = box_sample(args.points)
    r = performance(wing, IPMC(), voltage=voltage, pitch=pitch, speed=speed)
    angle = np.degrees(np.asarray(r.flapping_angle))
    ok = np.asarray(r.coupling_converged)
    reason = np.asarray(
        strip_validity(
            wing, frequency=r.frequency, speed=speed, tip_deflection=r.tip_deflection
        ).reason
    )
    inside = ok & (reason == 0)
    limit, _ = measured_flapping_limit()
    thrust, net = np.asarray(r.thrust), np.asarray(r.net_lift_pair)
    print(f"design box of config.yaml, {args.points} points (uniform, seed 1), motion in air:")
    print(f"  coupled solve converged               {ok.mean():.4f}")
    print(f"  inside the strip theory's domain      {inside.mean():.4f}")
    print(f"  flapping angle > linear limit {limit:.2f} deg: {np.mean(ok & (angle > limit)):.4f}")
    print(f"    and inside the strip domain         {np.mean(inside & (angle > limit)):.4f}")
    print(f"  largest flapping angle inside [deg]   {angle[inside].max():.2f}")
    print(f"  inside with thrust > 0                {int(np.sum(inside & (thrust > 0)))}")
    print(
        f"  inside with thrust > 0, net lift > 0  {int(np.sum(inside & (thrust > 0) & (net > 0)))}"
    )


if __name__ == "__main__":
    main()
