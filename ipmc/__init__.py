"""IPMC flapping-wing model and parametric-study toolkit.

Physics core (pure numpy/scipy, SI units, angles in radians, frequencies in Hz):

- :mod:`ipmc.physics.geometry`  -- wing geometry (:class:`~ipmc.physics.geometry.Wing`) and the
seed's species
- :mod:`ipmc.physics.material`  -- IPMC material laws (:class:`~ipmc.physics.material.IPMC`)
- :mod:`ipmc.physics.structure` -- assumed-modes electromechanical cantilever, frequency domain
- :mod:`ipmc.physics.aero`      -- DeLaurier (1993) modified strip theory
- :mod:`ipmc.physics.wing`      -- structure-to-aero coupling: cycle-mean lift, thrust, power

The model and every choice it makes are documented in ``docs/model.md`` of the project.
"""

__version__ = "0.1.0"
