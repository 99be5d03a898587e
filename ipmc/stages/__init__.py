"""Pipeline stages: the only code that reads a config section and runs one stage.

One module per stage of ``workflow/rules``, or a few for a large stage (``fidelity``,
``fidelity_fit``, ``fidelity_points``, ``fidelity_sobol``; ``design_search``,
``design_search_files``, ``design_search_uvlm``; ``sensitivity`` and ``sensitivity_surrogate``);
each ``run_*`` function is what one rule's script calls. The names of the files they write are
in :mod:`ipmc.study.formats`.
Stages compose the analysis (:mod:`ipmc.analysis`), the study layer (:mod:`ipmc.study`) and the
physics (:mod:`ipmc.physics`); nothing below imports a stage.
"""
