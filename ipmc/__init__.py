"""IPMC flapping-wing model and parametric-study toolkit.

Physics core (pure numpy/scipy, SI units, angles in radians, frequencies in Hz):

- :mod:`ipmc.geometry`  -- wing geometry (:class:`~ipmc.geometry.Wing`) and the seed's species
- :mod:`ipmc.material`  -- IPMC material laws (:class:`~ipmc.material.IPMC`)
- :mod:`ipmc.structure` -- assumed-modes electromechanical cantilever, frequency domain
- :mod:`ipmc.aero`      -- DeLaurier (1993) modified strip theory
- :mod:`ipmc.wing`      -- structure-to-aero coupling: cycle-mean lift, thrust, power

The model and every choice it makes are documented in ``docs/model.md`` of the project.
"""

__version__ = "0.1.0"
