"""The table of a separated point's describing function ``D(A)`` (model.md sec. 3.8.3).

Between two stall crossings the remainder gain ``D(A)`` of
:mod:`ipmc.physics.aeroelastic_describing` is analytic in ``v = asinh(sqrt(A / k - 1))``
(``k``: the crossing at the segment's start), below the first crossing in ``A`` itself. Each
segment is interpolated on Chebyshev nodes of the first kind in that variable (the
decomposed rule of :func:`~ipmc.physics.aeroelastic_describing.gain`, through the strip
kernel, at each node), which converges geometrically, the faster the narrower the segment
(:func:`_node_counts`); for fast evaluation the interpolant is re-expanded on :data:`PIECES`
equal pieces of its variable into local Chebyshev series of :data:`TERMS` terms (a fixed
linear map of its coefficients), summed by Clenshaw's recurrence with their exact derivative.
Against the rule, relative to ``|Z| + |D|``, on 3333 points of the design box at 12
amplitudes each up to the cap of 90 deg: at most 1.7e-7, 99 % within 8.6e-8, median 2.7e-9
(``benchmarks/bench_aeroelastic.py --part table``), below the rule's own error at large
amplitudes (~1e-7 at 1 rad with 8 nodes per arc).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ipmc.physics.aeroelastic_describing import crossings, gain, series_gain

__all__ = ["GainTable", "build_table", "table_gain"]

SEGMENTS = 3  # below the first crossing (beyond the series), after the first, after the second
PIECES = 8
TERMS = 12
CHUNK_ELEMENTS = 1 << 14  # kernel elements per call: its buffers stay in the L2 cache
NARROW, WIDE, WIDEST = 2.0, 3.0, 4.0  # [-]: the v-spans beyond which a segment takes more nodes


@dataclass(frozen=True)
class GainTable:
    """The pieces of ``D(A)`` of each point, one set per segment.

    Segment 0 runs from the series' limit (attached base; 0 for a separated one) to the first
    crossing ``k_1``, in ``A`` itself; segment 1 from ``k_1`` to ``k_2`` (or the cap) and
    segment 2 from ``k_2`` to the cap, each in ``v`` of its crossing. Arrays (points,
    segments); an absent segment has ``start = stop = nan`` and ``pair = -1``.
    """

    start: np.ndarray  # [rad]
    stop: np.ndarray  # [rad]
    kink: np.ndarray  # the crossing k of a segment in v [rad] (clamped > 0); 0 for one in A
    span: np.ndarray  # v at the segment's stop (in v), or stop - start (in A)
    pair: np.ndarray  # int: the pair of a present segment, -1 for an absent one
    # the local Chebyshev coefficients, (TERMS, 2, pairs * PIECES) real: the real and
    # imaginary parts of a piece's TERMS coefficients in one column, gathered per term by the
    # evaluation (Clenshaw's recurrence has real coefficients in xi: each part is summed
    # alone, bit for bit as in complex)
    columns: np.ndarray
    series_limit: np.ndarray  # (points,): the series applies for A <= series_limit
    cap: np.ndarray  # (points,): the largest amplitude tabulated [rad]


def _nodes(n):
    """Chebyshev points of the first kind ``cos(pi (m + 1/2) / n)`` and the cosine matrix."""
    theta = math.pi * (np.arange(n) + 0.5) / n
    return np.cos(theta), np.cos(np.outer(theta, np.arange(n)))


@lru_cache(maxsize=8)
def _local_matrix(n):
    """The map (n, PIECES * TERMS) from the coefficients of a degree ``n - 1`` Chebyshev series
    on ``[-1, 1]`` to those of its local series of TERMS terms on each piece (interpolation at
    the pieces' first-kind points)."""
    xi, cosines = _nodes(TERMS)
    transform = cosines * (2.0 / TERMS)
    transform[:, 0] *= 0.5  # values at the local points -> local coefficients
    edges = np.linspace(-1.0, 1.0, PIECES + 1)
    out = np.zeros((n, PIECES, TERMS))
    for q in range(PIECES):
        x = 0.5 * (edges[q] + edges[q + 1]) + 0.5 * (edges[q + 1] - edges[q]) * xi
        values = np.cos(np.outer(np.arange(n), np.arccos(np.clip(x, -1.0, 1.0))))
        out[:, q, :] = values @ transform
    return out.reshape(n, PIECES * TERMS).astype(complex)


def _chebyshev(values, cosines):
    """Coefficients (rows, n) of the interpolant through ``values`` (rows, n) at the first-kind
    points; explicit sums over the nodes (a row's result is its own)."""
    n = values.shape[-1]
    a = np.zeros(values.shape, dtype=complex)
    for m in range(n):
        a += values[:, m, None] * cosines[m]
    a *= 2.0 / n
    a[:, 0] *= 0.5
    return a


def _segment_bounds(c, cap):
    """(start, stop, kink) of the three segments of every point of ``c`` and the series'
    limit."""
    point = np.arange(c.a_0.size)
    (upper, lower), attached = crossings(c, point)
    k_1, k_2 = np.minimum(upper[0], lower[0]), np.maximum(upper[0], lower[0])
    limit = np.where(attached, np.minimum(c.series_limit, k_1), 0.0)
    start = np.stack([limit, k_1, k_2], axis=1)
    stop = np.stack([np.minimum(k_1, cap), np.minimum(k_2, cap), cap], axis=1)
    kink = np.stack([np.zeros_like(k_1), k_1, k_2], axis=1)
    present = start < stop
    start, stop = np.where(present, start, np.nan), np.where(present, stop, np.nan)
    return start, stop, np.where(present, kink, np.nan), limit


def _node_counts(span, in_v, nodes):
    """Chebyshev nodes of each segment: ``nodes`` (the setting) for a segment in ``v`` of span
    up to :data:`WIDE`, two thirds of it up to :data:`NARROW` and half for a segment in ``A``
    or narrower; half as many again beyond :data:`WIDEST` (a mean angle within ~0.3 deg of the
    stall angle). The interpolant converges geometrically with a ratio that falls with the
    span over the strip of analyticity's half-width ``pi / 2``."""
    half, two_thirds, more = max(8, nodes // 2), max(8, (2 * nodes) // 3), (3 * nodes) // 2
    count = np.where(in_v & (span > NARROW), two_thirds, half)
    count = np.where(in_v & (span > WIDE), nodes, count)
    return np.where(in_v & (span > WIDEST), more, count)


def build_table(c, cap, nodes):
    """The :class:`GainTable` of every point of ``c`` up to the amplitudes ``cap`` [rad] with
    up to ``nodes`` Chebyshev nodes per segment: the decomposed rule (:func:`gain`) at each
    node."""
    n_points = c.a_0.size
    cap = np.broadcast_to(cap, (n_points,)).astype(float)
    start, stop, kink, limit = _segment_bounds(c, cap)
    in_v = np.isfinite(start) & (np.arange(SEGMENTS) > 0)  # segments 1 and 2: in v
    # a_0 on the stall angle (k -> 0) keeps a finite map: v at the cap ~ 11 at most
    k = np.where(in_v, np.maximum(kink, 1e-9 * stop), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = stop / np.where(in_v, k, 1.0)
        span = np.where(in_v, np.arcsinh(np.sqrt(ratio - 1.0)), stop - start)
    rows, segment = np.nonzero(np.isfinite(start))
    pair = np.full((n_points, SEGMENTS), -1)
    pair[rows, segment] = np.arange(rows.size)
    columns = np.zeros((TERMS, 2, rows.size * PIECES))
    counts = _node_counts(span[rows, segment], in_v[rows, segment], nodes)
    for count in np.unique(counts):
        group = np.flatnonzero(counts == count)
        x, cosines = _nodes(int(count))
        step = max(1, CHUNK_ELEMENTS // (int(count) * 2 * c.arc_nodes.size))
        for begin in range(0, group.size, step):
            g = group[begin : begin + step]
            r, seg = rows[g], segment[g]
            u = 0.5 * (1.0 + x) * span[r, seg][:, None]
            kink, first = k[r, seg][:, None], start[r, seg][:, None]
            amplitude = np.where(in_v[r, seg][:, None], kink * np.cosh(u) ** 2, first + u)
            values = gain(c, np.repeat(r, count), amplitude.reshape(-1))
            a = _chebyshev(values.reshape(g.size, int(count)), cosines)
            # one matrix product per pair (a stack): a point's pieces do not depend on others
            local = (a[:, None, :] @ _local_matrix(int(count)))[:, 0, :]
            local = local.reshape(g.size * PIECES, TERMS).T  # (TERMS, pieces)
            pieces = (g[:, None] * PIECES + np.arange(PIECES)).ravel()
            columns[:, 0, pieces], columns[:, 1, pieces] = local.real, local.imag
    return GainTable(
        start=start,
        stop=stop,
        kink=k,
        span=span,
        pair=pair,
        columns=columns,
        series_limit=limit,
        cap=cap,
    )


def _clenshaw(c, xi, derivative):
    """``sum_l c_l T_l(xi)`` at ``xi`` (items,) for coefficients ``c`` (TERMS, 2, items): the
    real and imaginary parts (``[:, 0]``, ``[:, 1]``) each, and its ``d/dxi``; in place."""
    shape = c.shape[1:]
    b1, b2, t = np.zeros(shape), np.zeros(shape), np.empty(shape)
    d1, d2 = (np.zeros(shape), np.zeros(shape)) if derivative else (None, None)
    two = 2.0 * xi
    for m in range(c.shape[0] - 1, 0, -1):
        if derivative:  # d1, d2 = 2 b1 + two d1 - d2, d1
            np.multiply(two, d1, out=t)
            t += 2.0 * b1
            t -= d2
            d1, d2, t = t, d1, d2
        # b1, b2 = c[m] + two b1 - b2, b1
        np.multiply(two, b1, out=t)
        t += c[m]
        t -= b2
        b1, b2, t = t, b1, b2
    value = xi * b1
    value += c[0]
    value -= b2
    if not derivative:
        return value, None
    slope = xi * d1
    slope += b1
    slope -= d2
    return value, slope


def _complex(parts):
    """The complex array of real and imaginary parts (2, items)."""
    out = np.empty(parts.shape[1:], dtype=complex)
    out.real, out.imag = parts
    return out


def table_gain(c, table, rows, amplitude, derivative=False):
    """``D`` (and with ``derivative`` ``A dD/dA``) at amplitudes (rows, stations) of the table's
    points ``rows``: the series up to its limit, the segments' pieces beyond; and which
    amplitudes lie within the table (``A <= cap``)."""
    value = np.zeros(amplitude.shape, dtype=complex)
    slope = np.zeros_like(value) if derivative else None
    row = np.broadcast_to(rows[:, None], amplitude.shape)
    series = amplitude <= table.series_limit[rows][:, None]
    short = series & (amplitude <= c.short_limit[rows][:, None])
    for mask, terms in ((short, c.short_terms), (series & ~short, None)):
        if mask.any():  # the short series (its first terms) where it is exact already
            out = series_gain(c, row[mask], amplitude[mask], derivative, terms)
            if derivative:
                value[mask], slope[mask] = out
            else:
                value[mask] = out
    segment = np.full(amplitude.shape, -1)
    starts, stops = table.start[rows], table.stop[rows]
    for s in range(SEGMENTS - 1, -1, -1):  # the first segment that holds A wins
        if np.isnan(starts[:, s]).all():
            continue  # absent for every row
        inside = (amplitude >= starts[:, s, None]) & (amplitude <= stops[:, s, None])
        inside &= ~series
        segment[inside] = s
    tabled = segment >= 0
    if tabled.any():
        r, s, a = row[tabled], segment[tabled], amplitude[tabled]
        flat = r * SEGMENTS + s
        span, k = table.span.ravel()[flat], table.kink.ravel()[flat]
        in_v = s > 0
        with np.errstate(invalid="ignore", divide="ignore"):
            root = np.sqrt(np.maximum(a / np.where(in_v, k, 1.0) - 1.0, 0.0))
            v = np.arcsinh(root, out=np.zeros_like(a), where=in_v)  # libm: where in v only
            x = np.where(in_v, v, a - table.start.ravel()[flat]) / span
            dx = None
            if derivative:  # d x / d ln A: (A dv/dA) / span = 1 / (2 span tanh v) in v, A /
                # span in A
                dx = np.where(in_v, 0.5 / (span * np.tanh(np.maximum(v, 1e-300))), a / span)
        t = np.clip(x, 0.0, 1.0) * PIECES  # x in [0, 1] here
        q = np.minimum(t.astype(np.int64), PIECES - 1)
        xi = 2.0 * (t - q) - 1.0
        piece = table.pair.ravel()[flat] * PIECES + q
        parts = _clenshaw(np.take(table.columns, piece, axis=2), xi, derivative)
        val = _complex(parts[0])
        der = None
        if derivative:  # d xi / dx = 2 PIECES
            der = _complex(parts[1]) * (2.0 * PIECES) * dx
        # below a clamped crossing (a_0 within 1e-9 of the cap from the stall angle) the arc
        # is already half the cycle: the relay's first harmonic, D(A) = D(k) k / A
        relay = in_v & (a < k)
        if relay.any():
            val = np.where(relay, val * k / np.where(relay, a, 1.0), val)
            if derivative:
                der = np.where(relay, -val, der)
        value[tabled] = val
        if derivative:
            slope[tabled] = der
    return value, slope, series | tabled
