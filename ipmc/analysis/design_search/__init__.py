"""Design search beyond the three species: the IPMC wing with the most net lift for the least
power over a box of geometries and operating points (the nominal material), with constraints
(self-propelled, net lift > 0, model validity), exact fronts, local polishing, robustness under
the Monte-Carlo study's uncertainty and picked designs with honest flags.

Modules: :mod:`.space` (variables, unit box, nested samples, batched solver evaluation),
:mod:`.front` (objectives, constraints, exact non-dominated sets), :mod:`.local` (batched
derivative-free search about a front), :mod:`.polish` (the polishing: local search and SLSQP),
:mod:`.search` (chunks -> fronts -> polished fronts -> Dataset),
:mod:`.robust` (uncertainty of front designs), :mod:`.picks` (picked designs and flags),
:mod:`.voltage` (lowest self-propelled lifting voltage per geometry).
"""
