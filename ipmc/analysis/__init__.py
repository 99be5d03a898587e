"""Analyses on top of the study layer: uncertainty, sensitivity, surrogates, multi-fidelity
surrogates, calibration, the design search and the reproduction of the seed. Each works on model
callables or on cubes; none reads a config section (that is :mod:`ipmc.stages`).
"""
