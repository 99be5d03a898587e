"""The physics core: pure numpy/scipy, SI units, angles in radians, frequencies in Hz.

- :mod:`ipmc.physics.units`     -- the one place of unit conversions (deg, Hz, gram-force)
- :mod:`ipmc.physics.checks`    -- input validation shared by the physics
- :mod:`ipmc.physics.geometry`  -- wing geometry (:class:`~ipmc.physics.geometry.Wing`)
- :mod:`ipmc.physics.material`  -- IPMC material laws (:class:`~ipmc.physics.material.IPMC`)
- :mod:`ipmc.physics.modes`     -- clamped-free beam modes, stable for every n
- :mod:`ipmc.physics.structure` -- assumed-modes electromechanical cantilever, frequency domain
- :mod:`ipmc.physics.aero`      -- DeLaurier (1993) modified strip theory
- :mod:`ipmc.physics.wing`      -- structure-to-aero coupling: cycle-mean lift, thrust, power
- :mod:`ipmc.physics.uvlm`      -- the UVLM tier: one design point through PteraSoftware's
  unsteady vortex-lattice solver, like for like with ``wing.performance``
- :mod:`ipmc.physics.uvlm_lattice` -- its PteraSoftware side (lattice, kinematics, runs),
  imported lazily (the package itself is only loaded on the first run)
- :mod:`ipmc.physics.nonlinear` -- the fast large-amplitude model: the inextensible elastica
  by harmonic balance, tabulated once per loss factor, batched over designs
- :mod:`ipmc.physics.rod` -- the large-amplitude reference: one design as a PyElastica
  Cosserat rod; :mod:`ipmc.physics.rod_elastica` its PyElastica side, imported lazily
- :mod:`ipmc.physics.validity`  -- the strip theory's validity domain (``hd/U``, ``k``,
  ``AR``): a reason code per point and the one-line refusal (``docs/validity.md``)

Nothing here imports from the rest of :mod:`ipmc`; the model is documented in ``docs/model.md``.
"""
