"""Build the self-contained HTML study report from the study's files.

:func:`build_report` loads every input (netCDF cubes and analysis files, JSON documents,
Snakemake benchmark tables), runs the section functions of :mod:`ipmc.report.sections`, renders
``templates/report.html`` (Jinja2, autoescape on, inline CSS, figures as data URIs: no external
URL) and writes the HTML atomically. Optionally the main figures are also written as PNG files
for Snakemake's own ``--report``.
"""

from __future__ import annotations

import csv
import datetime as _dt
import hashlib
import os
import time
from collections.abc import Iterable, Mapping
from pathlib import Path

import jinja2
import xarray as xr
import yaml

from ipmc.report import sections as S
from ipmc.study.io import (
    git_commit,
    load_netcdf,
    open_netcdf,
    package_versions,
    read_json,
    write_bytes,
)

CUBE_KINDS = ("frequency_response", "operating_grid", "material_sweeps", "monte_carlo")

INPUT_KEYS = (
    "cubes",
    "frequency_response",
    "operating_grid",
    "material_sweeps",
    "monte_carlo",
    "uncertainty",
    "sensitivity",
    "sensitivity_maps",
    "surrogates",
    "calibration",
    "calibration_per_species",
    "calibration_joint",
    "reproduction",
    "benchmarks",
)
"""Recognised keys of ``inputs``; per-species keys take a list of files (or a folder).
``cubes`` takes any list of study cubes: each is filed under its ``study_kind`` attribute
(the first cube of each kind in the list is used; a cube named after its kind wins)."""

PER_FILE_KEYS = ("uncertainty", "sensitivity", "sensitivity_maps", "surrogates")

MAIN_FIGURES = ("fig-08", "fig-13", "fig-15", "fig-mc-net_lift-speed", "fig-pit")
"""Figures also written as PNG files for Snakemake's ``--report`` (when present)."""

VERSION_PACKAGES = (
    "ipmc",
    "numpy",
    "scipy",
    "xarray",
    "netCDF4",
    "dask",
    "scikit-learn",
    "SALib",
    "matplotlib",
    "jinja2",
    "snakemake",
    "pyyaml",
)

DEFAULT_COMMAND = "snakemake -j2 --profile workflow/profiles/default"


def _as_list(value) -> list[Path]:
    if value is None:
        return []
    if isinstance(value, str | os.PathLike):
        p = Path(value)
        if p.is_dir():
            return sorted(q for q in p.rglob("*") if q.suffix in (".nc", ".json", ".tsv"))
        return [p]
    return [Path(v) for v in value]


def _open_nc(path: Path) -> xr.Dataset:
    return load_netcdf(path)  # verified: a damaged input fails the report in one line


def _read_json_or_csv(path: Path):
    if path.suffix == ".csv":
        with path.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
        for r in rows:
            for k in ("seed", "project", "ratio"):
                try:
                    r[k] = float(r[k])
                except (KeyError, TypeError, ValueError):
                    pass
        return rows
    return read_json(path)


def _read_benchmark(path: Path) -> dict:
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh, delimiter="\t"))
    out = {"jobs": len(rows)}
    for col in ("s", "max_rss", "cpu_time"):
        vals = []
        for r in rows:
            try:
                vals.append(float(r[col]))
            except (KeyError, TypeError, ValueError):
                continue
        out[col] = sum(vals) if col != "max_rss" else (max(vals) if vals else None)
    return out


def _benchmark_rule(path: Path, root: Path | None) -> str:
    """Rule name of a benchmark file ``benchmarks/{rule}[/{wildcards}].tsv``."""
    parts = path.with_suffix("").parts
    if "benchmarks" in parts:
        return parts[parts.index("benchmarks") + 1]
    return path.stem


def load_study(
    inputs: Mapping[str, object], config: Mapping, report_dir: Path, provenance: Mapping
) -> S.Study:
    """Read every input file into a :class:`~ipmc.report.sections.Study`."""
    study = S.Study(config=config, report_dir=Path(report_dir), provenance=dict(provenance))
    inputs = dict(inputs)
    for kind, path in _cubes_by_kind(_as_list(inputs.pop("cubes", None))).items():
        inputs.setdefault(kind, path)
    for p in _as_list(inputs.pop("calibration", None)):  # per_species.json, joint.json
        inputs.setdefault(f"calibration_{p.stem}", p)
    for key, value in inputs.items():
        paths = _as_list(value)
        if key not in PER_FILE_KEYS and key != "benchmarks" and len(paths) > 1:
            raise ValueError(f"input {key!r} takes one file, got {len(paths)}")
        for p in paths:
            if not p.exists():
                study.missing.append(str(p))
                continue
            if key == "benchmarks":
                rule = _benchmark_rule(p, None)
                b = _read_benchmark(p)
                old = study.benchmarks.get(rule)
                if old:  # several jobs (wildcards) of one rule: sum wall/cpu time, max RSS
                    b = {
                        "jobs": old["jobs"] + b["jobs"],
                        "s": (old["s"] or 0) + (b["s"] or 0),
                        "cpu_time": (old["cpu_time"] or 0) + (b["cpu_time"] or 0),
                        "max_rss": max(old["max_rss"] or 0, b["max_rss"] or 0),
                    }
                study.benchmarks[rule] = b
                continue
            if key == "surrogates" and p.suffix != ".json":
                continue  # the training set (.nc) is not shown; the audit (.json) is
            fkey = _file_key(key, p)
            study.paths[fkey] = p
            if p.suffix == ".nc":
                study.datasets[fkey] = _open_nc(p)
            elif p.suffix in (".json", ".csv"):
                study.documents[fkey] = _read_json_or_csv(p)
    return study


def _cubes_by_kind(paths: list[Path]) -> dict[str, Path]:
    """Study cubes filed by their ``study_kind`` attribute (else by file name)."""
    found: dict[str, list[Path]] = {}
    for p in paths:
        if not p.exists():
            continue
        with open_netcdf(p) as ds:  # verified, attrs only
            kind = str(ds.attrs.get("study_kind", p.stem))
        found.setdefault(kind, []).append(p)
    return {k: next((p for p in v if p.stem == k), v[0]) for k, v in found.items()}


def _file_key(key: str, path: Path) -> str:
    """``operating_grid``; per-species files ``uncertainty/{species}``,
    ``sensitivity/{species}`` (maps: ``sensitivity/{species}_maps``),
    ``surrogates/{species}/{target}``."""
    if key == "surrogates":
        return f"surrogates/{path.parent.name}/{path.stem}"
    if key in ("sensitivity", "sensitivity_maps"):
        return f"sensitivity/{path.stem}"
    if key in PER_FILE_KEYS:
        return f"{key}/{path.stem}"
    return key


def _package_commit(config_path) -> str:
    """Commit of the config's folder, else of the checkout that holds the ipmc package."""
    import ipmc

    for where in (
        Path(config_path).resolve().parent if config_path else None,
        Path(ipmc.__file__).resolve().parents[1],
    ):
        commit = git_commit(where)
        if not commit.startswith("unknown"):
            return commit
    return "unknown"


def default_provenance(config: Mapping, config_path: str | os.PathLike | None = None) -> dict:
    """Config YAML and sha256, git commit, versions, the reproducing command."""
    if config_path and Path(config_path).exists():
        raw = Path(config_path).read_bytes()
        yaml_text = raw.decode()
    else:
        yaml_text = yaml.safe_dump(dict(config), sort_keys=False)
        raw = yaml_text.encode()
    command = DEFAULT_COMMAND
    if config_path and Path(config_path).name != "config.yaml":
        command += f" --configfile {Path(config_path).as_posix()}"
    return {
        "config_path": str(config_path) if config_path else "(in memory)",
        "config_yaml": yaml_text,
        "config_sha256": hashlib.sha256(raw).hexdigest(),
        "git_commit": _package_commit(config_path),
        "versions": package_versions(VERSION_PACKAGES),
        "command": command,
    }


def run_provenance(
    config: Mapping, configfiles: Iterable[str | os.PathLike] = (), *, command: str | None = None
) -> dict:
    """Provenance of a workflow run: the effective (merged) config rendered as YAML, the
    sha256 of its canonical JSON (``ipmc.study.config.sha256_of``), the config files and the command
    that reproduces the study (``snakemake -j2`` plus the run's ``--configfile`` options)."""
    from ipmc.study.config import sha256_of

    files = [Path(f).as_posix() for f in configfiles]
    extra = [f for f in files if Path(f).as_posix() != "config/config.yaml"]
    reproduce = DEFAULT_COMMAND + "".join(f" --configfile {f}" for f in extra)
    prov = {
        "config_path": ", ".join(files) or "config/config.yaml",
        "config_yaml": yaml.safe_dump(_builtin_containers(config), sort_keys=False),
        "config_sha256": sha256_of(_builtin_containers(config)),
        "command": reproduce,
    }
    if command:
        prov["command_ran"] = command
    return prov


def _builtin_containers(obj):
    """Plain dicts/lists of a Snakemake config (its Namedlist/dict subclasses dump badly)."""
    if isinstance(obj, Mapping):
        return {str(k): _builtin_containers(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_builtin_containers(v) for v in obj]
    return obj


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("ipmc.report", "templates"),
        autoescape=jinja2.select_autoescape(["html"], default=True),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["fmt"] = S.fmt
    return env


def render(sections: list[S.Section], *, title: str, provenance: Mapping) -> str:
    """The HTML text of the report."""
    return (
        _environment()
        .get_template("report.html")
        .render(title=title, sections=sections, provenance=provenance)
    )


def build_report(
    inputs: Mapping[str, object],
    config: Mapping,
    output: str | os.PathLike,
    *,
    config_path: str | os.PathLike | None = None,
    provenance: Mapping | None = None,
    figures_dir: str | os.PathLike | None = None,
    figure_names: Iterable[str] = MAIN_FIGURES,
    title: str = "IPMC flapping-wing study",
    strict: bool = False,
) -> Path:
    """Write the self-contained HTML report to ``output`` (atomically) and return its path.

    Parameters
    ----------
    inputs : mapping
        File paths by key (:data:`INPUT_KEYS`); the per-species keys take lists (or a folder).
        Missing keys or files leave their sections out with a note.
    config : mapping
        The study configuration that ran (decides which studies were disabled).
    output : path
        The HTML file, normally ``results/report/index.html``.
    config_path : path, optional
        The config file (its bytes give the sha256 shown in the provenance section).
    provenance : mapping, optional
        Overrides of :func:`default_provenance` (``git_commit``, ``command``, ``versions``...).
    figures_dir : path, optional
        Also write :data:`MAIN_FIGURES` there as ``{figure id}.png`` (Snakemake ``--report``).
    strict : bool
        Raise on a failing section instead of replacing it by a note (tests).
    """
    start = time.perf_counter()
    output = Path(output)
    prov = default_provenance(config, config_path)
    prov.update(provenance or {})
    prov.setdefault("generated", _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M:%S UTC"))
    study = load_study(inputs, config, output.parent, prov)
    sections = S.all_sections(study, strict=strict)
    prov["build_seconds"] = f"{time.perf_counter() - start:.1f}"
    html = render(sections, title=title, provenance=prov)
    write_bytes(html.encode("utf-8"), output)
    if figures_dir is not None:
        figs = {f.id: f for s in sections for f in s.figures}
        for name in figure_names:
            fig = figs.get(name)
            data = fig.image.png if fig else _placeholder_png()
            write_bytes(data, Path(figures_dir) / f"{name}.png")
    return output


def _placeholder_png() -> bytes:
    """A small PNG saying the figure is left out (keeps Snakemake's declared outputs)."""
    from ipmc.report import figures as F

    fig, axes = F._new(width=4.0, height=1.2)
    axes[0, 0].axis("off")
    axes[0, 0].text(0.5, 0.5, "left out: input disabled in the config", ha="center", va="center")
    return F.encode(fig).png
