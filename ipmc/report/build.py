"""Build the self-contained HTML study report from the study's files.

:func:`build_report` loads every input (:func:`ipmc.report.reader.load_study`), builds the
sections of :data:`ipmc.report.sections.SECTIONS`, renders ``templates/report.html`` (Jinja2,
autoescape on, inline CSS, figures as data URIs: no external URL) and writes the HTML
atomically. Optionally the main figures are also written as PNG files for Snakemake's own
``--report``.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import os
import time
from collections.abc import Iterable, Mapping
from pathlib import Path

import jinja2
import yaml

import ipmc
from ipmc.report import figures as F
from ipmc.report.blocks import Section, fmt
from ipmc.report.reader import INPUT_KEYS, load_study
from ipmc.report.sections import build_sections
from ipmc.study.config import sha256_of
from ipmc.study.io import write_bytes
from ipmc.study.provenance import PROVENANCE_PACKAGES, git_commit, package_versions

__all__ = [
    "INPUT_KEYS",
    "MAIN_FIGURES",
    "build_report",
    "default_provenance",
    "render",
    "run_provenance",
]

MAIN_FIGURES = ("fig-08", "fig-13", "fig-15", "fig-mc-net_lift-speed", "fig-pit")
"""Figures also written as PNG files for Snakemake's ``--report`` (when present)."""

DEFAULT_COMMAND = "snakemake -j2 --profile workflow/profiles/default"


def _package_commit(config_path) -> str:
    """Commit of the config's folder, else of the checkout that holds the ipmc package."""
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
        "versions": package_versions(PROVENANCE_PACKAGES),
        "command": command,
    }


def run_provenance(
    config: Mapping, configfiles: Iterable[str | os.PathLike] = (), *, command: str | None = None
) -> dict:
    """Provenance of a workflow run: the effective (merged) config rendered as YAML, the
    sha256 of its canonical JSON (``ipmc.study.config.sha256_of``), the config files and the
    command that reproduces the study (``snakemake -j2`` plus the run's ``--configfile``s)."""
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
    env.filters["fmt"] = fmt
    return env


def render(sections: list[Section], *, title: str, provenance: Mapping) -> str:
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
        File paths by key (:data:`ipmc.report.reader.INPUT_KEYS`); the per-species keys take
        lists (or a folder). Missing keys or files leave their sections out with a note.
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
    sections = build_sections(study, strict=strict)
    prov["build_seconds"] = f"{time.perf_counter() - start:.1f}"
    html = render(sections, title=title, provenance=prov)
    write_bytes(html.encode("utf-8"), output)
    if figures_dir is not None:
        figs = {f.id: f for s in sections for f in s.figures}
        for name in figure_names:
            fig = figs.get(name)
            image = fig.image if fig else F.encode(F.placeholder("left out: input not produced"))
            write_bytes(image.png, Path(figures_dir) / f"{name}.png")
    return output
