"""Which job made a pipeline file, and whether it is the job the current config asks for.

A sealed file is whole and unchanged (:mod:`ipmc.study.io`), but it may still be *foreign*:
built by another clone, with another seed, distribution or code, then copied over the study's
own. Its seal is valid and Snakemake sees nothing (the path, and the metadata of the job that
once wrote it, are the same), so the readers must ask. One mechanism, for every file kind:

- the *job identity* of a file is its producing rule's name, its ``params`` (every entry
  but ``expected``: the study spec, the stage's config section, the chunk, the code hash...)
  and the hashes of its inputs' identities (a chain: an uncertainty file made from another
  cube is another identity): what determines its content. Inside a Snakemake job,
  :func:`from_snakemake` (called by ``ipmc.stages.common.log_to``) records the job's
  identity, and every file that :func:`ipmc.study.io.write_netcdf` /
  :func:`~ipmc.study.io.write_json` writes carries it
  (netCDF attrs / JSON keys :data:`JOB_ATTR` and :data:`JOB_SHA_ATTR`, inside the seal);
- a consuming rule has ``params: expected=expected_inputs`` (``workflow/rules/common.smk``):
  for each input path, the identity its producing rule would give it under the current
  config, computed from that rule's own ``params``. :func:`from_snakemake` registers them,
  and every verified read of a registered path (:func:`ipmc.study.io.verify_netcdf`,
  :func:`~ipmc.study.io.read_json`) asks :func:`problem`: a file of another identity is refused
  in one line naming the file and the first entries that differ, with the fix (delete it and
  rerun snakemake, which rebuilds it).

Files written outside a job (the CLI, tests) carry no identity, and reads outside a job check
nothing. Light on imports: the Snakefile imports it.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Mapping

from ipmc.study.config.spec import canonical_json, sha256_of

__all__ = [
    "JOB_ATTR",
    "JOB_SHA_ATTR",
    "differences",
    "expect",
    "from_snakemake",
    "job_attrs",
    "job_identity",
    "problem",
    "producer_identity",
    "set_job",
]

JOB_ATTR = "ipmc_job"
"""netCDF attribute / JSON key: the canonical JSON of the identity of the job that wrote it."""
JOB_SHA_ATTR = "ipmc_job_sha256"
"""netCDF attribute / JSON key: :func:`~ipmc.study.config.sha256_of` of that identity."""

NOT_IDENTITY = frozenset({"expected"})
"""``params`` entries that are not part of a job's identity (the identities of its inputs)."""

_JOB: dict = {}
_EXPECTED: dict[str, dict] = {}


def job_identity(rule: str, params: Mapping, inputs: Mapping[str, str] | None = None) -> dict:
    """The identity of a job of ``rule`` with ``params`` (JSON-normalised, ``expected`` left
    out) reading ``inputs`` (input path -> SHA-256 of that file's identity): a chain, so that a
    file made from another cube carries another identity, even with the same ``params``."""
    kept = {str(k): v for k, v in params.items() if k not in NOT_IDENTITY}
    chain = {str(k): str(v) for k, v in (inputs or {}).items()}
    return json.loads(canonical_json({"rule": str(rule), "params": kept, "inputs": chain}))


def set_job(identity: Mapping | None) -> None:
    """Record the identity of the running job (None: no job; files then carry none)."""
    _JOB.clear()
    if identity is not None:
        _JOB.update(identity)


def job_attrs() -> dict[str, str]:
    """The attributes a file written now carries ({} outside a job)."""
    if not _JOB:
        return {}
    return {JOB_ATTR: canonical_json(_JOB), JOB_SHA_ATTR: sha256_of(_JOB)}


def _key(path: str | os.PathLike) -> str:
    return os.path.normpath(os.path.abspath(path))


def expect(expected: Mapping[str, Mapping] | None) -> None:
    """Register the identity each input path must carry (replacing earlier registrations)."""
    _EXPECTED.clear()
    for path, identity in (expected or {}).items():
        _EXPECTED[_key(path)] = dict(identity)


def differences(found, wanted, path: str = "", limit: int = 3) -> list[str]:
    """The first ``limit`` leaves where two JSON values differ, as ``key.path: a (file) != b
    (config)``; each value cut to 60 characters."""

    def show(value) -> str:
        text = "absent" if value is _ABSENT else json.dumps(value, sort_keys=True)
        return text if len(text) <= 60 else text[:57] + "..."

    if isinstance(found, dict) and isinstance(wanted, dict):
        out: list[str] = []
        for key in sorted(set(found) | set(wanted)):
            sub = f"{path}.{key}" if path else str(key)
            out += differences(found.get(key, _ABSENT), wanted.get(key, _ABSENT), sub, limit)
            if len(out) >= limit:
                return out[:limit]
        return out
    if found == wanted:
        return []
    return [f"{path or 'identity'}: {show(found)} in the file, {show(wanted)} asked for"]


_ABSENT = object()


def problem(path: str | os.PathLike, stamp_sha, stamp_json) -> str | None:
    """Why ``path`` is refused (for ``ipmc.study.io.CorruptFileError``), or None: it was
    registered by :func:`expect` and its stamp (``JOB_SHA_ATTR`` and ``JOB_ATTR`` values, or
    None) is not the expected identity's."""
    wanted = _EXPECTED.get(_key(path))
    if wanted is None or stamp_sha == sha256_of(wanted):
        return None
    if stamp_sha is None:
        return (
            f"made by no job of this workflow (no {JOB_SHA_ATTR}: an older version, or copied "
            "from elsewhere), not from the current config"
        )
    try:
        found = json.loads(str(stamp_json))
    except ValueError:
        found = None
    what = "; ".join(differences(found, wanted)) or f"{JOB_SHA_ATTR} {str(stamp_sha)[:12]}"
    return f"a foreign file, made from another config or code than asked for ({what})"


def from_snakemake() -> bool:
    """Inside a Snakemake ``script:`` job (its ``snakemake`` object in ``__main__``): record the
    job's identity (:func:`set_job`) and its inputs' expected identities (:func:`expect`).
    Returns whether it was a job."""
    found = [
        v
        for v in vars(sys.modules.get("__main__", sys)).values()
        if type(v).__name__ == "Snakemake" and hasattr(v, "params") and hasattr(v, "rule")
    ]
    if not found:
        return False
    job = found[0]
    params = dict(job.params.items())
    expected = dict(params.get("expected") or {})
    inputs = {path: sha256_of(identity) for path, identity in expected.items()}
    set_job(job_identity(job.rule, params, inputs))
    expect(expected)
    return True


def producer_identity(rules, path: str, wildcards_type, identity_of) -> dict | None:
    """The identity the producing rule of ``path`` among Snakemake's ``rules`` would give it
    now (None: no producer): its name, its ``params`` evaluated at the path's wildcards, and
    the hashes of its own inputs' identities (``identity_of(input path)``, the memoised caller).

    For ``workflow/rules/common.smk``; a params function must take the wildcards alone (the
    project's do), ``wildcards_type`` builds them (``snakemake.iocontainers.Wildcards``).
    """
    for rule in rules:
        if not rule.is_producer(path):
            continue
        wildcards = wildcards_type(fromdict=rule.get_wildcards(path))
        params = {}
        for name, value in rule.params.items():
            if name in NOT_IDENTITY:
                continue
            params[name] = value(wildcards) if callable(value) else value
        inputs = {}
        for source in rule.expand_input(wildcards)[0]:
            identity = identity_of(str(source))
            if identity is not None:
                inputs[str(source)] = sha256_of(identity)
        return job_identity(rule.name, params, inputs)
    return None
