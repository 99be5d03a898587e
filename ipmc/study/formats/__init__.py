"""The pipeline's file formats: one small module per stage's files, imported both by the code
that writes a file (:mod:`ipmc.stages`) and by the code that reads it (:mod:`ipmc.report`, the
tests' synthetic study), so that a name is written once.

- :mod:`~ipmc.study.formats.calibration`: ``results/calibration/*.json``;
- :mod:`~ipmc.study.formats.design_search`: ``results/design/``, and the design search's
  vocabulary (variables, outputs, fronts, picks, counts) that labels every file of it;
- :mod:`~ipmc.study.formats.fidelity`: ``results/fidelity/``;
- :mod:`~ipmc.study.formats.reproduction`: ``results/reproduction/``;
- :mod:`~ipmc.study.formats.sensitivity`: ``results/sensitivity/``;
- :mod:`~ipmc.study.formats.surrogate`: ``results/surrogates/`` (beside the stored GP's own
  names, :mod:`ipmc.analysis.surrogate`).

The study cubes and shards are described by :mod:`ipmc.study.cube` (its output registries) and
:mod:`ipmc.study.experiments` (the axes), the stored surrogates by
:mod:`ipmc.analysis.surrogate` and :mod:`ipmc.analysis.fidelity` (which write them), the
uncertainty files by :mod:`ipmc.analysis.uncertainty`. These modules hold names only (variables,
dimensions, attributes, JSON keys, file names, format identifiers) and import nothing else of
the package: no computation, no file access.
"""
