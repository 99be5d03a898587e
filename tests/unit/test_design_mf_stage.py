"""ipmc.stages.design_mf and design_mf_audit on synthetic runs: the runs table, the search file
with a fixed design variable (the default box's clamp length), and the verified front judged on
the direct runs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from ipmc.analysis.design_search.mf import fit_targets
from ipmc.stages.design_mf import runs_table, training_mask
from ipmc.stages.design_mf_audit import search_dataset
from ipmc.study.config import check_config
from ipmc.study.config.design_search import design_part, design_spec

REPO = Path(__file__).resolve().parents[2]
CONFIG = check_config(
    yaml.safe_load((REPO / "config/config.yaml").read_text()),
    REPO / "workflow/schemas/config.schema.yaml",
)
SPEC = design_part(design_spec(CONFIG), "mf")
NAMES = ["length", "width", "thickness", "voltage", "pitch", "speed"]  # clamp_length fixed


def _records(n=14, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        u = rng.random(6)
        strip = {
            "lift": 1e-3 * (1 + u[0]),
            "thrust": 1e-4 * (u[1] - 0.5),
            "power": 1e-5 * (1 + u[2]),
            "net_lift_pair": 1e-3 * (u[0] - 0.3),
            "flapping_angle": 0.1,
        }
        uvlm = {k: 0.8 * v + 1e-6 * np.sin(3 * u[3]) for k, v in strip.items()}
        uvlm["power_pair"] = 2 * uvlm["power"]
        split = 1 if i >= n - 3 else 0
        out.append(
            {
                "round": 0,
                "index": i,
                "split": split,
                "candidate": -1,
                "u": u.tolist(),
                "strip": strip,
                "reason": 0,
                "message": "",
                "outputs": uvlm,
            }
        )
    return out


def test_search_file_with_a_fixed_variable_and_a_front_of_direct_runs_only():
    table = runs_table(_records(), NAMES)
    train = training_mask(table)
    assert train.sum() == 11 and not np.any(train & (table["split"] == 1))
    models = fit_targets(
        table["u"][train],
        NAMES,
        {t: table[f"uvlm_{t}"][train] for t in ("lift", "thrust", "power", "net_lift_pair")},
        {t: table[f"strip_{t}"][train] for t in ("lift", "thrust", "power", "net_lift_pair")},
        max_iterations=2,
        n_starts=1,
        seed=0,
    )
    ds = search_dataset(table, models, NAMES, SPEC)
    assert ds["clamp_length"].shape == (14,) and np.all(ds["clamp_length"].values == 0.0)
    front = ds["verified_run"].values
    assert np.all(ds["uvlm_thrust"].values[front] >= 0)
    assert np.all(ds["uvlm_net_lift_pair"].values[front] > 0)
    assert np.all(ds["split"].values[front] != 1)  # held-out runs are not the search's answer
    # every training run has its leave-one-out interval, every held-out run the final fit's
    assert np.all(ds["mf_lower_thrust"].values <= ds["mf_upper_thrust"].values)
