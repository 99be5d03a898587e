"""Small synthetic study files in the planned ``results/`` layout, for testing the report.

The numbers are *not* physics: smooth analytic shapes of the right order of magnitude, so that
the report's framework (loading, sections, figures, templates, the browser test) can be exercised
without running the study. Only the tests and ``python -m ipmc.report.synthetic DIR`` use it.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import xarray as xr

SPECIES = ("aeshna_multicolor", "anax_parthenope_julius", "sympetrum_frequens")
_PEAK_HZ = {"aeshna_multicolor": 21.0, "anax_parthenope_julius": 10.8, "sympetrum_frequens": 8.4}
_PEAK_M = {
    "aeshna_multicolor": 1.12e-3,
    "anax_parthenope_julius": 5.98e-3,
    "sympetrum_frequens": 12.54e-3,
}
_LENGTH = {"aeshna_multicolor": 0.040, "anax_parthenope_julius": 0.053, "sympetrum_frequens": 0.067}
_MASS = {
    "aeshna_multicolor": 240e-6,
    "anax_parthenope_julius": 382e-6,
    "sympetrum_frequens": 265e-6,
}
_BEST_SPEED = {"aeshna_multicolor": 7.1, "anax_parthenope_julius": 5.1, "sympetrum_frequens": 4.0}
_BEST_LIFT_GF = {
    "aeshna_multicolor": 0.06,
    "anax_parthenope_julius": 0.99,
    "sympetrum_frequens": 1.16,
}
INPUTS = ("youngs_modulus", "loss_factor", "strain_scale", "thickness", "air_density")
OUTPUTS = ("lift", "thrust", "net_lift_pair")
GF = 9.80665e-3


def _attrs(title: str, seed: int = 1234) -> dict:
    return {
        "title": title,
        "source": "ipmc 0.1.0 (synthetic test data), git 0000000",
        "config_sha256": "0" * 64,
        "seed": seed,
        "history": "written by ipmc.report.synthetic",
    }


def _resonance(f, f0, peak, eta=0.09):
    r = f / f0
    return peak * eta / np.sqrt((1 - r**2) ** 2 + eta**2) / np.sqrt(1 + (f / 60.0) ** 2)


def frequency_response() -> xr.Dataset:
    f = np.linspace(0.5, 40.0, 160)
    span = np.linspace(0.0, 1.0, 41)
    lam = np.array([1.875104, 4.694091, 7.854757])
    sig = np.array([0.7340955, 1.0184673, 0.9992245])
    shapes = np.cosh(lam[:, None] * span) - np.cos(lam[:, None] * span)
    shapes -= sig[:, None] * (np.sinh(lam[:, None] * span) - np.sin(lam[:, None] * span))
    shapes /= np.abs(shapes[:, -1:])
    w = np.stack([_resonance(f, _PEAK_HZ[s], _PEAK_M[s]) for s in SPECIES])
    length = np.array([_LENGTH[s] for s in SPECIES])
    fn = np.array([_PEAK_HZ[s] * (lam / lam[0]) ** 2 for s in SPECIES])
    ds = xr.Dataset(
        {
            "tip_deflection": (("species", "frequency"), w),
            "flapping_angle": (("species", "frequency"), np.arctan(w / length[:, None])),
            "natural_frequency": (("species", "mode"), fn),
            "mode_shape": (("species", "mode", "span_fraction"), np.stack([shapes] * 3)),
            "operating_frequency": ("species", np.array([_PEAK_HZ[s] for s in SPECIES])),
            "validation_tip_deflection": ("frequency", _resonance(f, 16.0, 0.9e-3)),
        },
        coords={
            "species": list(SPECIES),
            "frequency": f,
            "mode": [1, 2, 3],
            "span_fraction": span,
        },
    )
    meta = {
        "tip_deflection": ("m", "tip deflection amplitude at 1 V"),
        "flapping_angle": ("rad", "flapping angle atan(|W|/L)"),
        "natural_frequency": ("Hz", "natural frequency"),
        "mode_shape": ("1", "mode shape normalised to unit tip deflection"),
        "operating_frequency": ("Hz", "operating (first-mode peak) frequency"),
        "validation_tip_deflection": ("m", "tip deflection of the 38 x 3 x 0.3 mm beam at 1 V"),
        "frequency": ("Hz", "excitation frequency"),
        "span_fraction": ("1", "position along the free length x/L"),
    }
    for k, (u, ln) in meta.items():
        ds[k].attrs.update(units=u, long_name=ln)
    ds.attrs.update(_attrs("frequency response"))
    return ds


def _lift_curve(s, speed, pitch_rad, voltage):
    """Per-wing mean lift [N]: peak at the seed's speed, parabola in pitch, ~V^2."""
    u0 = _BEST_SPEED[s]
    shape = np.exp(-(((speed - u0) / 2.5) ** 2))
    pitch = 1 - ((np.rad2deg(pitch_rad) - 7.6) / 12.0) ** 2
    return _BEST_LIFT_GF[s] * GF * shape * pitch * voltage**2


def operating_grid() -> xr.Dataset:
    voltage = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    pitch = np.deg2rad(np.linspace(0.0, 14.0, 15))
    pitch = np.sort(np.append(pitch, np.deg2rad(6.5)))
    speed = np.linspace(1.0, 8.0, 15)
    methods = ["section75", "strip"]
    v, p, u = np.meshgrid(voltage, pitch, speed, indexing="ij")
    lift = np.stack([np.stack([_lift_curve(s, u, p, v) * k for k in (1.0, 0.85)]) for s in SPECIES])
    thrust = np.stack(
        [
            np.stack([(0.01 - 0.002 * (np.rad2deg(p) - 6.5)) * np.tanh(v) * k for k in (1.0, 0.9)])
            for s in SPECIES
        ]
    )
    mass = np.array([_MASS[s] for s in SPECIES])
    net = 2 * (lift - mass[:, None, None, None, None] * 9.80665)
    dims = ("species", "aero_method", "voltage", "pitch", "speed")
    ds = xr.Dataset(
        {
            "lift": (dims, lift),
            "thrust": (dims, thrust),
            "net_lift_pair": (dims, net),
            "valid": (dims, np.ones(lift.shape, dtype=bool)),
            "wing_mass": ("species", mass),
            "operating_frequency": ("species", np.array([_PEAK_HZ[s] for s in SPECIES])),
            "flapping_angle": (
                ("species", "voltage"),
                np.arctan(np.outer([_PEAK_M[s] / _LENGTH[s] for s in SPECIES], voltage)),
            ),
        },
        coords={
            "species": list(SPECIES),
            "aero_method": methods,
            "voltage": voltage,
            "pitch": pitch,
            "speed": speed,
        },
    )
    meta = {
        "lift": ("N", "cycle-mean lift of one wing"),
        "thrust": ("N", "cycle-mean thrust of one wing"),
        "net_lift_pair": ("N", "net lift of a pair 2 (L - m g)"),
        "wing_mass": ("kg", "wing mass"),
        "operating_frequency": ("Hz", "operating frequency"),
        "flapping_angle": ("rad", "flapping angle"),
        "voltage": ("V", "voltage amplitude"),
        "pitch": ("rad", "pitch angle theta_a"),
        "speed": ("m s-1", "flight speed"),
    }
    for k, (un, ln) in meta.items():
        ds[k].attrs.update(units=un, long_name=ln)
    ds.attrs.update(_attrs("operating grid"))
    return ds


def monte_carlo(n_sample: int = 64) -> xr.Dataset:
    rng = np.random.default_rng(7)
    voltage = np.array([1.0, 3.0, 5.0])
    speed = np.linspace(1.0, 8.0, 8)
    mass = np.array([_MASS[s] for s in SPECIES])
    scale = rng.lognormal(0.0, 0.25, size=(len(SPECIES), n_sample))
    v, u = np.meshgrid(voltage, speed, indexing="ij")
    lift = np.stack(
        [
            scale[i][:, None, None] * _lift_curve(s, u, np.deg2rad(6.5), v)[None]
            for i, s in enumerate(SPECIES)
        ]
    )
    thrust = 0.01 * scale[..., None, None] * np.tanh(v)[None, None] * np.ones_like(lift)
    net = 2 * (lift - mass[:, None, None, None] * 9.80665)
    dims = ("species", "sample", "voltage", "speed")
    ds = xr.Dataset(
        {
            "lift": (dims, lift),
            "thrust": (dims, thrust),
            "net_lift_pair": (dims, net),
            "valid": (dims, np.ones(lift.shape, dtype=bool)),
            "youngs_modulus": (("species", "sample"), 0.4546e9 * scale),
        },
        coords={
            "species": list(SPECIES),
            "sample": np.arange(n_sample),
            "voltage": voltage,
            "speed": speed,
        },
    )
    for k, (un, ln) in {
        "lift": ("N", "cycle-mean lift of one wing"),
        "thrust": ("N", "cycle-mean thrust of one wing"),
        "net_lift_pair": ("N", "net lift of a pair"),
        "youngs_modulus": ("Pa", "Young's modulus"),
        "voltage": ("V", "voltage amplitude"),
        "speed": ("m s-1", "flight speed"),
    }.items():
        ds[k].attrs.update(units=un, long_name=ln)
    ds.attrs.update(_attrs("Monte-Carlo study", seed=20260101))
    return ds


def sensitivity(species: str) -> tuple[xr.Dataset, xr.Dataset]:
    """Sobol (solver), solver-vs-surrogate comparison and Morris, in ipmc.sensitivity's layout."""
    rng = np.random.default_rng(sum(map(ord, species)))
    n_in, n_out = len(INPUTS), len(OUTPUTS)
    st = np.sort(rng.uniform(0.0, 0.8, size=(n_out, n_in)), axis=1)[:, ::-1]
    s1 = st * rng.uniform(0.6, 0.95, size=st.shape)
    conf = np.full(st.shape, 0.05)
    both = np.stack([s1, st], axis=-1)
    dims = ("target", "input")
    ds = xr.Dataset(
        {
            "S1": (dims, s1),
            "S1_conf": (dims, conf),
            "ST": (dims, st),
            "ST_conf": (dims, conf),
            "direct": ((*dims, "index"), both),
            "direct_conf": ((*dims, "index"), np.stack([conf, conf], axis=-1)),
            "surrogate": ((*dims, "index"), both * rng.uniform(0.9, 1.1, size=both.shape)),
            "surrogate_conf": ((*dims, "index"), np.stack([conf, conf], axis=-1) * 0.8),
            "mu_star": (dims, st * 2.0e-3),
            "mu_star_conf": (dims, st * 2.0e-4),
            "sigma": (dims, s1 * 1.3e-3),
        },
        coords={"target": list(OUTPUTS), "input": list(INPUTS), "index": ["S1", "ST"]},
    )
    ds.attrs.update(_attrs(f"sensitivity {species}"))
    voltage = np.array([1.0, 3.0, 5.0])
    speed = np.linspace(1.0, 8.0, 6)
    base = rng.uniform(0.0, 1.0, size=(n_in, 1, 1))
    grid = base * (0.5 + 0.5 * np.sin(voltage[None, :, None] + speed[None, None, :] / 3.0) ** 2)
    mdims = ("input", "voltage", "speed")
    maps = xr.Dataset(
        {"ST": (mdims, grid), "S1": (mdims, grid * 0.8)},
        coords={"input": list(INPUTS), "voltage": voltage, "speed": speed},
    )
    maps["voltage"].attrs.update(units="V", long_name="voltage amplitude")
    maps["speed"].attrs.update(units="m s-1", long_name="flight speed")
    maps.attrs.update(_attrs(f"sensitivity maps {species}"), target="net_lift_pair")
    return ds, maps


def surrogate(species: str, target: str) -> dict:
    """The JSON of ``ipmc.surrogate.save`` (audit nested, refinement ``history``), plus the
    held-out predictions under ``audit.test`` for the parity plot."""
    rng = np.random.default_rng(len(species) * 31 + len(target))
    n = 40
    y = rng.normal(0.0, 1.0, n) * 1e-3
    std = np.full(n, 2e-4)
    pred = y + rng.normal(0.0, 1.0, n) * 2e-4
    audit = {
        "target": target,
        "target_units": "N",
        "n_train": 50,
        "n_test": n,
        "r2": float(1 - np.var(pred - y) / np.var(y)),
        "rmse": float(np.sqrt(np.mean((pred - y) ** 2))),
        "coverage": {"0.5": 0.52, "0.9": 0.88, "0.95": 0.93},
        "pit": rng.uniform(0, 1, n).tolist(),
        "flags": {
            "r2_below_min": False,
            "coverage_90_out_of_range": target == "thrust",
            "length_scale_at_lower_bound": [],
            "n_out_of_bounds": 0,
        },
        "trusted": target != "thrust",
        "test": {"y": y.tolist(), "mean": pred.tolist(), "std": std.tolist()},
    }
    return {
        "format": "ipmc-surrogate-1",
        "target": target,
        "target_units": "N",
        "n_train": 50,
        "audit": audit,
        "history": [
            {"round": i, "n_train": 20 + 10 * i, "rmse": 1e-3 / (1 + i), "r2": 0.9}
            for i in range(4)
        ],
        "meta": {"species": species},
    }


def _fit(value_scale: float, targets: dict) -> dict:
    return {
        "parameters": {
            "youngs_modulus": {
                "value": 0.9e9 * value_scale,
                "se": 0.05e9,
                "se_status": "ok",
                "at_bound": False,
                "scale": "log",
            },
            "strain_scale": {
                "value": 1.1e-5,
                "se": None,
                "se_status": "underdetermined",
                "at_bound": False,
                "scale": "log",
            },
        },
        "targets": targets,
        "cost": 0.5,
        "dof": 1,
    }


def _target(reported: float, ratio: float) -> dict:
    return {
        "reported": reported,
        "model": reported * ratio,
        "ratio": ratio,
        "residual": float(np.log(ratio)),
        "weight": 1.0,
        "kind": "log",
    }


def calibration() -> tuple[dict, dict]:
    """``per_species.json`` and ``joint.json`` in the layout of ipmc.calibration.calibrate_seed."""
    per = {
        s: _fit(
            1.0,
            {"frequency": _target(_PEAK_HZ[s], 1.01), "tip_deflection": _target(_PEAK_M[s], 0.9)},
        )
        for s in SPECIES
    }
    by_group = {
        s: {"frequency": _target(_PEAK_HZ[s], r)}
        for s, r in zip(SPECIES, (1.3, 0.8, 1.1), strict=True)
    }
    joint = _fit(1.05, {f"{g}/{t}": v for g, ts in by_group.items() for t, v in ts.items()})
    joint["by_group"] = by_group
    joint["verdict"] = {
        "focus": "frequency",
        "worst_group": SPECIES[0],
        "max_factor_off": 1.3,
        "consistent_within_10pct": False,
        "summary": "At the joint optimum the frequency ratios model/reported are 1.3, 0.8, 1.1.",
    }
    return per, joint


def uncertainty(mc_species: xr.Dataset) -> xr.Dataset:
    """The per-species statistics file, in the layout of ``ipmc.uncertainty``."""
    from ipmc.uncertainty import analyze_monte_carlo

    cube = mc_species.drop_vars(["valid", "youngs_modulus"])
    return analyze_monte_carlo(cube, variables=["lift", "thrust", "net_lift_pair"])


def reproduction_rows() -> list[dict]:
    rows = [
        {
            "quantity": "validation beam resonance (Hz)",
            "species": "validation_beam",
            "seed": 16.0,
            "project": 16.0,
            "ratio": 1.0,
            "note": "closed form",
        }
    ]
    for s in SPECIES:
        rows.append(
            {
                "quantity": "frequency of the peak (Hz)",
                "species": s,
                "seed": _PEAK_HZ[s],
                "project": _PEAK_HZ[s] * 0.7,
                "ratio": 0.7,
                "note": "1/L^2 law",
            }
        )
        rows.append(
            {
                "quantity": "peak tip deflection at 1 V (mm)",
                "species": s,
                "seed": _PEAK_M[s] * 1e3,
                "project": _PEAK_M[s] * 1.1e3,
                "ratio": 1.1,
                "note": "",
            }
        )
    return rows


def write_study(root: str | Path, *, n_sample: int = 64) -> dict[str, object]:
    """Write every synthetic input under ``root`` and return the ``inputs`` mapping of paths."""
    root = Path(root)
    (root / "cubes").mkdir(parents=True, exist_ok=True)
    paths: dict[str, object] = {}
    for name, ds in {
        "frequency_response": frequency_response(),
        "operating_grid": operating_grid(),
        "monte_carlo": monte_carlo(n_sample),
    }.items():
        p = root / "cubes" / f"{name}.nc"
        ds.to_netcdf(p)
        paths[name] = str(p)
    sens, maps, surr = [], [], []
    (root / "sensitivity").mkdir(exist_ok=True)
    for s in SPECIES:
        ds, mp = sensitivity(s)
        ds.to_netcdf(root / "sensitivity" / f"{s}.nc")
        mp.to_netcdf(root / "sensitivity" / f"{s}_maps.nc")
        sens.append(str(root / "sensitivity" / f"{s}.nc"))
        maps.append(str(root / "sensitivity" / f"{s}_maps.nc"))
        (root / "surrogates" / s).mkdir(parents=True, exist_ok=True)
        for t in OUTPUTS:
            doc = surrogate(s, t)
            (root / "surrogates" / s / f"{t}.json").write_text(json.dumps(doc, indent=1))
            surr.append(str(root / "surrogates" / s / f"{t}.json"))
    unc = []
    (root / "uncertainty").mkdir(exist_ok=True)
    mc = monte_carlo(n_sample)
    for s in SPECIES:
        stats = uncertainty(mc.sel(species=s))
        stats.to_netcdf(root / "uncertainty" / f"{s}.nc")
        unc.append(str(root / "uncertainty" / f"{s}.nc"))
    paths["uncertainty"] = unc
    paths["sensitivity"] = sens
    paths["sensitivity_maps"] = maps
    paths["surrogates"] = surr
    (root / "calibration").mkdir(exist_ok=True)
    per, joint = calibration()
    (root / "calibration" / "per_species.json").write_text(json.dumps(per, indent=1))
    (root / "calibration" / "joint.json").write_text(json.dumps(joint, indent=1))
    paths["calibration_per_species"] = str(root / "calibration" / "per_species.json")
    paths["calibration_joint"] = str(root / "calibration" / "joint.json")
    (root / "reproduction").mkdir(exist_ok=True)
    (root / "reproduction" / "table.json").write_text(json.dumps(reproduction_rows(), indent=1))
    paths["reproduction"] = str(root / "reproduction" / "table.json")
    bench = root / "benchmarks"
    bench.mkdir(exist_ok=True)
    header = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
    for rule, sec in {
        "frequency_response": 1.5,
        "operating_grid": 12.25,
        "monte_carlo": 30.0,
    }.items():
        (bench / f"{rule}.tsv").write_text(
            header + f"{sec}\t0:00:{int(sec):02d}\t100\t200\t90\t95\t1\t2\t80\t{sec}\n"
        )
    paths["benchmarks"] = sorted(str(p) for p in bench.glob("*.tsv"))
    return paths


SYNTHETIC_CONFIG = {
    "species": list(SPECIES),
    "seed": 1234,
    "frequency_response": {"enabled": True, "frequency_min": 0.5, "frequency_max": 40.0},
    "operating_grid": {"enabled": True},
    "monte_carlo": {"enabled": True, "samples": 64},
    "sensitivity": {"enabled": True},
    "surrogate": {"enabled": True},
    "calibration": {"enabled": True},
}


if __name__ == "__main__":  # pragma: no cover - manual demo
    from ipmc.report.build import build_report

    out = Path(sys.argv[1] if len(sys.argv) > 1 else "synthetic_report")
    inputs = write_study(out / "results")
    build_report(inputs, SYNTHETIC_CONFIG, out / "results" / "report" / "index.html")
    print(out / "results" / "report" / "index.html")
