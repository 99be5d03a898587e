"""The modal IPMC cantilever against an independent finite-element beam.

Reference: an Euler-Bernoulli cantilever discretised with Hermite cubic elements (consistent
mass, the same complex modulus c11 = Y (1 + j eta)), loaded by the voltage through the same
electrical degree of freedom as the seed's eq. 26: the charge q couples to the beam through
Psi = -h13 h^2 / (2 L_t) (w'(L_f) - w'(0)) (the actuation is a uniform bending moment, whose
virtual work is M (w'(L_f) - w'(0))) and Cinv = h / (eps33 b L_t). The FE shares no code with
the package: its discretisation, mass, stiffness, material laws and solver (a banded LU of
the bordered system) are written here. With 120 elements its discretisation error is below
1e-6 in 0.5-40 Hz (checked against 240 elements below), so it stands in for the continuum.

Tolerance 0.5 % (required of the structural model over 0.5-40 Hz): model.md sec. 1 reports ~2e-4 for
the 6-mode, statically corrected sum against a 120-element FE; the seed's plain sum is off by up to
~45 % near the first antiresonance, so 0.5 % separates a correct model from an uncorrected or wrong
one.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import solve_banded

from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.structure import frequency_response
from ipmc.seed import SPECIES

FREQUENCIES = np.linspace(0.5, 40.0, 80)  # Hz, the band the structural model must cover
BAND = 3  # half bandwidth of the Hermite beam with (w, w') per node, and of the border


def _strain(material: IPMC, omega):
    s = 1j * omega
    return material.strain_scale * (-216.0 * (s + 15.0) / ((s + 0.6) * (s + 14.0) * (s + 11000.0)))


def _element_matrices(le):
    k = (
        np.array(
            [
                [12.0, 6 * le, -12.0, 6 * le],
                [6 * le, 4 * le**2, -6 * le, 2 * le**2],
                [-12.0, -6 * le, 12.0, -6 * le],
                [6 * le, 2 * le**2, -6 * le, 4 * le**2],
            ]
        )
        / le**3
    )
    m = (
        np.array(
            [
                [156.0, 22 * le, 54.0, -13 * le],
                [22 * le, 4 * le**2, 13 * le, -3 * le**2],
                [54.0, 13 * le, 156.0, -22 * le],
                [-13 * le, -3 * le**2, -22 * le, 4 * le**2],
            ]
        )
        * le
        / 420.0
    )
    return k, m


def _to_banded(a, band):
    """LAPACK banded storage ab[band + i - j, j] = a[i, j] for |i - j| <= band."""
    n = a.shape[0]
    ab = np.zeros((2 * band + 1, n), dtype=a.dtype)
    for offset in range(-band, band + 1):
        diag = np.diagonal(a, offset)
        if offset >= 0:
            ab[band - offset, offset:] = diag
        else:
            ab[band - offset, : n + offset] = diag
    return ab


def fe_free_response(wing: Wing, material: IPMC, frequency, voltage=1.0, n_elements=120):
    """Tip deflection, tip slope, charge and nodal deflections of the FE beam (free tip)."""
    L, b, h = wing.length, wing.width, wing.thickness
    total = L + wing.clamp_length
    le = L / n_elements
    ke, me = _element_matrices(le)
    ndof = 2 * (n_elements + 1)
    K = np.zeros((ndof, ndof))
    M = np.zeros((ndof, ndof))
    for e in range(n_elements):
        K[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += ke
        M[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += me
    K, M = K[2:, 2:], M[2:, 2:]  # clamp: w(0) = w'(0) = 0
    n = ndof - 2
    c11 = material.youngs_modulus * (1 + 1j * material.loss_factor)
    EI = c11 * b * h**3 / 12.0
    rho_a = material.density * b * h
    stiff = _to_banded(np.pad(K, ((0, 1), (0, 1))), BAND)
    mass = _to_banded(np.pad(M, ((0, 1), (0, 1))), BAND)
    out = {"tip_deflection": [], "tip_slope": [], "charge": [], "nodes": []}
    for f in np.atleast_1d(frequency):
        omega = 2 * np.pi * f
        h13 = _strain(material, omega) * c11 / material.permittivity
        psi = -h13 * h**2 / (2 * total)  # coupling with the tip slope (root slope is 0)
        ab = EI * stiff - omega**2 * rho_a * mass
        ab[BAND - 1, n] = psi  # A[n-1, n]
        ab[BAND + 1, n - 1] = psi  # A[n, n-1]
        ab[BAND, n] = h / (material.permittivity * b * total)  # Cinv
        rhs = np.zeros(n + 1, dtype=complex)
        rhs[n] = voltage
        x = solve_banded((BAND, BAND), ab, rhs)
        out["tip_deflection"].append(x[n - 2])
        out["tip_slope"].append(x[n - 1])
        out["charge"].append(x[n])
        out["nodes"].append(np.concatenate([[0.0], x[0:n:2]]))
    return {k: np.array(v) for k, v in out.items()}


def _relative_error(model, reference):
    return np.max(np.abs(model / reference - 1))


def test_fe_reference_is_converged():
    # The FE's own discretisation error (120 vs 240 elements) must be far below the 0.5 %
    # tolerance: 1e-6.
    wing, material = SPECIES["sympetrum_frequens"], IPMC()
    f = FREQUENCIES[::8]
    coarse = fe_free_response(wing, material, f)["tip_deflection"]
    fine = fe_free_response(wing, material, f, n_elements=240)["tip_deflection"]
    assert _relative_error(coarse, fine) < 1e-6


@pytest.mark.parametrize("name", sorted(SPECIES))
def test_modal_response_agrees_with_fe(name):
    wing, material = SPECIES[name], IPMC()
    fe = fe_free_response(wing, material, FREQUENCIES)
    r = frequency_response(wing, material, FREQUENCIES)
    assert _relative_error(r.tip_deflection, fe["tip_deflection"]) < 5e-3
    assert _relative_error(r.tip_slope, fe["tip_slope"]) < 5e-3
    assert _relative_error(r.charge, fe["charge"]) < 5e-3


@pytest.mark.parametrize("name", ["aeshna_multicolor", "validation_beam"])
def test_deflection_shape_agrees_with_fe(name):
    # w(x) at the FE nodes, relative to the largest |w| along the beam at each frequency
    # (pointwise ratios are ill-posed near the nodes of the shape): 0.5 %. The slope shape is
    # checked through the tip slope above and by differentiating here.
    wing, material = SPECIES[name], IPMC()
    f = FREQUENCIES[::4]
    fe = fe_free_response(wing, material, f, n_elements=40)
    x = np.linspace(0.0, wing.length, 41)
    r = frequency_response(wing, material, f)
    shape = r.deflection(x)
    scale = np.max(np.abs(fe["nodes"]), axis=-1, keepdims=True)
    assert np.max(np.abs(shape - fe["nodes"]) / scale) < 5e-3
    # slope: central differences of the modal deflection shape (O(dx^2) ~ 1e-5 relative)
    xs = np.linspace(0.1, 0.9, 9) * wing.length
    dx = 1e-6 * wing.length
    numeric = (r.deflection(xs + dx) - r.deflection(xs - dx)) / (2 * dx)
    slope = r.slope(xs)
    assert np.max(np.abs(slope - numeric) / np.max(np.abs(slope), axis=-1, keepdims=True)) < 1e-5


def test_strong_coupling_agrees_with_fe():
    # A material with a strong coupling (3 d^2 c11 / eps33 ~ 16 % at DC) over 0.01-40 Hz:
    # the FE carries the same electrical DOF, so the closed-form elimination of q is checked
    # where it matters; the one-way model (coupling=False) misses it by several percent.
    wing = SPECIES["anax_parthenope_julius"]
    material = IPMC(strain_scale=1e-4, permittivity=0.1)
    f = np.geomspace(0.01, 40.0, 40)
    fe = fe_free_response(wing, material, f)
    r = frequency_response(wing, material, f)
    assert _relative_error(r.tip_deflection, fe["tip_deflection"]) < 5e-3
    assert _relative_error(r.charge, fe["charge"]) < 5e-3
    one_way = frequency_response(wing, material, f, coupling=False)
    assert _relative_error(one_way.tip_deflection, fe["tip_deflection"]) > 0.05


def test_mode_count_convergence():
    # Error against the FE for 4, 6 and 10 modes: decreasing, and 6 modes within 0.5 %
    # (the default). The seed's plain sum stays far off (model.md: ~45 % at 6 modes, still
    # ~11 % with every mode double precision can evaluate) -- shown for 6 and 10 modes.
    wing, material = SPECIES["anax_parthenope_julius"], IPMC()
    fe = fe_free_response(wing, material, FREQUENCIES)["tip_deflection"]
    errors = [
        _relative_error(
            frequency_response(wing, material, FREQUENCIES, n_modes=n).tip_deflection, fe
        )
        for n in (4, 6, 10)
    ]
    assert errors[0] > errors[1] > errors[2]
    assert errors[1] < 5e-3
    plain = [
        _relative_error(
            frequency_response(
                wing, material, FREQUENCIES, n_modes=n, static_correction=False
            ).tip_deflection,
            fe,
        )
        for n in (6, 10)
    ]
    assert plain[0] > 0.1 and plain[1] > 0.05
