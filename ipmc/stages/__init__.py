"""Pipeline stages: the only code that reads a config section and runs one stage.

One module per stage of ``workflow/rules``; each function here is what one rule's script calls.
Stages compose the analysis (:mod:`ipmc.analysis`), the study layer (:mod:`ipmc.study`) and the
physics (:mod:`ipmc.physics`); nothing below imports a stage.
"""
