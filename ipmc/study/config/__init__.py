"""The study configuration: strict reading, checks, and the per-study specification.

- :mod:`~ipmc.study.config.reading`: the config files and ``--config`` entries read again with
  a YAML reader that refuses a key given twice (:func:`check_sources`, :func:`load_config`,
  :func:`duplicate_keys`), and several files merged as the workflow merges its
  ``--configfile`` files, with the overlay marker ``_replace: true`` (:func:`load_configs`);
- :mod:`~ipmc.study.config.schema`: the JSON schema with readable messages and finite numbers
  (:func:`validate_schema`, :func:`load_schema`);
- :mod:`~ipmc.study.config.checks`: :func:`check_config`, the schema and then every check a
  JSON schema cannot express, run before Snakemake builds any job;
- :mod:`~ipmc.study.config.fidelity`, :mod:`~ipmc.study.config.design_search`: the checks of
  the stages' own sections (the design search's specification and chunks too);
- :mod:`~ipmc.study.config.spec`: :func:`study_spec`, :func:`result_spec` and their hash
  (:func:`sha256_of` of :func:`canonical_json`: a file's ``config_sha256``);
- :mod:`~ipmc.study.config.errors`: :class:`ConfigError`, every problem at once, one line each
  (key path, value, what is allowed).

The names below are imported from the package (``from ipmc.study.config import check_config``).
"""

from ipmc.study.config.checks import KINDS, MAX_CHUNKS, check_config
from ipmc.study.config.errors import ConfigError
from ipmc.study.config.reading import (
    REPLACE_KEY,
    check_sources,
    duplicate_keys,
    load_config,
    load_configs,
)
from ipmc.study.config.schema import load_schema, validate_schema
from ipmc.study.config.spec import (
    EXECUTION_KEYS,
    canonical_json,
    enabled_studies,
    name_regex,
    result_spec,
    sha256_of,
    study_names,
    study_spec,
)

__all__ = [
    "EXECUTION_KEYS",
    "KINDS",
    "MAX_CHUNKS",
    "REPLACE_KEY",
    "ConfigError",
    "canonical_json",
    "check_config",
    "check_sources",
    "duplicate_keys",
    "enabled_studies",
    "load_config",
    "load_configs",
    "load_schema",
    "name_regex",
    "result_spec",
    "sha256_of",
    "study_names",
    "study_spec",
    "validate_schema",
]
