"""The study layer: configuration, experiments, cubes, file formats, disk access and
config-to-physics adapters.

- :mod:`ipmc.study.domains`     -- the allowed range of every input (config, CLI, domain masks)
- :mod:`ipmc.study.config`      -- the config package: strict YAML reading, the schema and the
  checks (``check_config``), study specifications and their hash, the stages' own sections
- :mod:`ipmc.study.experiments` -- design of experiments: grids, unit-hypercube samples, input
  distributions, chunks
- :mod:`ipmc.study.cost`        -- points, jobs, CPU time and disk of a study before it runs; caps
- :mod:`ipmc.study.adapters`    -- config sections and input dicts to physics objects
- :mod:`ipmc.study.cube`        -- evaluation of design points and chunks, assembly of cubes
- :mod:`ipmc.study.validity`    -- the strip theory's validity mask of solved points
- :mod:`ipmc.study.formats`     -- one module per pipeline file format (writer and reader share it)
- :mod:`ipmc.study.io`          -- the only disk toucher: atomic, sealed netCDF/JSON files
- :mod:`ipmc.study.provenance`  -- the provenance every file records (versions, git, command)
"""
