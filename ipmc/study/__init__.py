"""The study layer: configuration, designs, cubes, disk access and config-to-physics adapters.

- :mod:`ipmc.study.domains`  -- the allowed range of every input (config, CLI, domain masks)
- :mod:`ipmc.study.config`   -- strict validation of the study configuration, study specifications
- :mod:`ipmc.study.experiments`   -- grids, unit-hypercube samples, input distributions, chunks
- :mod:`ipmc.study.cost`     -- points, jobs, CPU time and disk of a study before it runs; caps
- :mod:`ipmc.study.adapters` -- config sections and input dicts to physics objects
- :mod:`ipmc.study.cube`     -- evaluation of design points and chunks, assembly of cubes
- :mod:`ipmc.study.io`       -- the only disk toucher: atomic netCDF/JSON writes, provenance
"""
