"""Checked facts: the words of the report's conclusions, decided by rules from the numbers.

Every sentence of the report that states an optimum, a ranking, a sign or a probability is
built from one of these small pure functions, so that the rules hold everywhere:

- an extremum of a 1-D sweep (:func:`extremum`) at the edge of the swept range is "still
  rising (falling) at the upper (lower) end of the sweep", never an optimum;
- values within :data:`TIE_RTOL` of each other tie (:func:`rank`), and ties are said;
- where a quantity is positive or negative along a sweep (:func:`sign_runs`), so that thrust
  < 0 is called drag wherever a sentence could imply flight;
- a probability carries its interval (:func:`probability_phrase`);
- every number names its operating point (:func:`point_label`, :func:`taken_at`);
- a best design at a bound of its search box or at the model's validity limit is "at the
  bound: the optimum lies beyond the box", never an optimum (:func:`bound_phrase`,
  :func:`validity_phrase`); a design is called robust only when the lower end of its interval
  of P(success) reaches :data:`ROBUST_P` (:func:`robustness_phrase`); a value within
  :data:`TIE_RTOL` of a scale is "about zero" (:func:`about_zero`); a thrust < 0 is drag, the
  wing towed (:func:`thrust_phrase`).
- a design is said to fly only when a direct UVLM run gives it thrust >= 0 and net lift > 0
  (:func:`design_answer_phrase`): predictions and the strip model never make that claim, and
  when no verified design flies the sentence says so and names the closest one;
- a fitted scale factor is a bias only when it differs from 1 by more than
  :data:`BIAS_STANDARD_ERRORS` standard errors (:func:`scale_bias_phrase`);
- a count agrees with its noun (:func:`plural`: "1 cycle", "2 cycles");
- the largest of several probabilities is "at most p" only when p > 0; none at all is "0 at
  every ..." (:func:`largest_probability_phrase`);
- the held-out coverage of a surrogate's central 90 % intervals is "met" by one criterion
  everywhere in the report (:func:`coverage_verdict`): inside
  :data:`ipmc.analysis.surrogate.auditing.COVERAGE_90_RANGE`, the range the audits flag by.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ipmc.analysis.surrogate.auditing import COVERAGE_90_RANGE
from ipmc.report.blocks import fmt

__all__ = [
    "COVERAGE_MET",
    "ROBUST_P",
    "TIE_PERCENT",
    "TIE_RTOL",
    "Extremum",
    "Ranking",
    "SignRuns",
    "about_zero",
    "bound_phrase",
    "coverage_verdict",
    "design_answer_phrase",
    "extremum",
    "extremum_phrase",
    "join",
    "largest_probability_phrase",
    "plural",
    "point_label",
    "probability_phrase",
    "rank",
    "robustness_phrase",
    "scale_bias_phrase",
    "sign_phrase",
    "sign_runs",
    "taken_at",
    "thrust_phrase",
    "ties",
    "validity_phrase",
]

TIE_PERCENT = 1
"""Relative tolerance of a tie [%]: two numbers tie when they differ by at most 1 % of the
larger magnitude. The report prints three significant digits, so numbers closer than that
read as equal; a ranking between them would be noise."""

TIE_RTOL = TIE_PERCENT / 100
""":data:`TIE_PERCENT` as a fraction [1]."""

BIAS_STANDARD_ERRORS = 2.0
"""How many standard errors a fitted scale factor must lie from 1 to be called a bias (about
95 % two-sided for a normal estimate)."""

POSITIONS = ("interior", "lower end", "upper end", "flat", "only point")
"""Where an :class:`Extremum` lies in its sweep."""


@dataclass(frozen=True)
class Extremum:
    """The largest (``kind="maximum"``) or smallest value of a 1-D sweep.

    ``index`` is the position in the input arrays, ``x`` and ``value`` the abscissa and the
    value there, ``position`` one of :data:`POSITIONS` (``flat``: every value ties with the
    extremum within :data:`TIE_RTOL`), ``x_range`` the swept range (finite points).
    """

    kind: str
    index: int
    x: float
    value: float
    position: str
    x_range: tuple[float, float]

    @property
    def is_optimum(self) -> bool:
        """True only for an extremum inside the swept range."""
        return self.position == "interior"

    @property
    def at_edge(self) -> bool:
        return self.position in ("lower end", "upper end")


def ties(a: float, b: float, rtol: float = TIE_RTOL) -> bool:
    """Whether ``a`` and ``b`` differ by at most ``rtol`` of the larger magnitude."""
    return abs(a - b) <= rtol * max(abs(a), abs(b))


def extremum(x, y, kind: str = "maximum", *, rtol: float = TIE_RTOL) -> Extremum | None:
    """The extremum of ``y(x)`` over the finite points, with its place in the sweep.

    Parameters
    ----------
    x, y : array_like
        1-D, same length; ``x`` need not be sorted. Non-finite points are not part of the sweep.
    kind : {"maximum", "minimum"}
    rtol : float
        Relative tolerance of :func:`ties`: a sweep whose every value ties with the extremum is
        ``flat``.

    Returns
    -------
    Extremum or None
        None when no point is finite.
    """
    if kind not in ("maximum", "minimum"):
        raise ValueError(f"kind must be 'maximum' or 'minimum', got {kind!r}")
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.ndim != 1 or x.shape != y.shape:
        raise ValueError(f"x and y must be 1-D of one length, got shapes {x.shape}, {y.shape}")
    finite = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
    if finite.size == 0:
        return None
    order = finite[np.argsort(x[finite], kind="stable")]
    values = y[order]
    j = int(np.argmax(values) if kind == "maximum" else np.argmin(values))
    best = float(values[j])
    if order.size == 1:
        position = "only point"
    elif all(ties(float(v), best, rtol) for v in values):
        position = "flat"
    elif j == 0:
        position = "lower end"
    elif j == order.size - 1:
        position = "upper end"
    else:
        position = "interior"
    i = int(order[j])
    return Extremum(kind, i, float(x[i]), best, position, (float(x[order[0]]), float(x[order[-1]])))


def extremum_phrase(e: Extremum, *, value: str, at: str) -> str:
    """The predicate of a sentence about ``e``: ``"is still rising at the upper end of the
    sweep, 2.29 gf at 10.0 m/s"``; ``value`` and ``at`` are the formatted value and abscissa."""
    largest = e.kind == "maximum"
    if e.position == "interior":
        return f"is {'largest' if largest else 'smallest'} at {at}, {value}"
    if e.at_edge:
        upper = e.position == "upper end"
        trend = "rising" if largest == upper else "falling"
        return f"is still {trend} at the {e.position} of the sweep, {value} at {at}"
    if e.position == "flat":
        return f"does not change over the sweep (within {TIE_PERCENT} %), {value}"
    return f"is {value} at {at}, the only point of the sweep"


@dataclass(frozen=True)
class Ranking:
    """Labels ordered by value (best first) with the tie groups at both ends."""

    order: tuple[str, ...]
    values: Mapping[str, float]
    leaders: tuple[str, ...]
    trailers: tuple[str, ...]
    largest: bool

    @property
    def all_tie(self) -> bool:
        return len(self.leaders) == len(self.order)


def rank(
    values: Mapping[str, float], *, largest: bool = True, rtol: float = TIE_RTOL
) -> Ranking | None:
    """Rank ``values`` (labels -> numbers; non-finite ones are left out), ties kept together.

    ``leaders`` are the labels that tie with the best value, ``trailers`` those that tie with
    the worst; None when no value is finite.
    """
    good = {k: float(v) for k, v in values.items() if v is not None and math.isfinite(v)}
    if not good:
        return None
    order = tuple(sorted(good, key=lambda k: -good[k] if largest else good[k]))
    best, worst = good[order[0]], good[order[-1]]
    leaders = tuple(k for k in order if ties(good[k], best, rtol))
    trailers = tuple(k for k in order if ties(good[k], worst, rtol))
    return Ranking(order, good, leaders, trailers, largest)


def join(items: Sequence[str]) -> str:
    """``"a"``, ``"a and b"``, ``"a, b and c"``."""
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]


@dataclass(frozen=True)
class SignRuns:
    """Where a quantity is positive along a sweep: ``positive`` lists the ``(first, last)``
    abscissae of each run of positive values; counts of positive, negative and zero points."""

    positive: tuple[tuple[float, float], ...]
    n_positive: int
    n_negative: int
    n_zero: int

    @property
    def all_negative(self) -> bool:
        return self.n_negative > 0 and self.n_positive == 0 and self.n_zero == 0

    @property
    def all_positive(self) -> bool:
        return self.n_positive > 0 and self.n_negative == 0 and self.n_zero == 0


def sign_runs(x, y) -> SignRuns:
    """:class:`SignRuns` of ``y(x)`` over the finite points, in increasing ``x``."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.ndim != 1 or x.shape != y.shape:
        raise ValueError(f"x and y must be 1-D of one length, got shapes {x.shape}, {y.shape}")
    finite = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
    order = finite[np.argsort(x[finite], kind="stable")]
    xs, ys = x[order], y[order]
    runs, start = [], None
    for k, positive in enumerate(ys > 0):
        if positive and start is None:
            start = k
        if start is not None and (not positive or k == ys.size - 1):
            stop = k if positive else k - 1
            runs.append((float(xs[start]), float(xs[stop])))
            start = None
    return SignRuns(tuple(runs), int(np.sum(ys > 0)), int(np.sum(ys < 0)), int(np.sum(ys == 0)))


def _span(run: tuple[float, float], unit: str) -> str:
    a, b = run
    return f"{fmt(a)} {unit}" if a == b else f"{fmt(a)}–{fmt(b)} {unit}"


def sign_phrase(
    runs: SignRuns,
    *,
    quantity: str = "thrust",
    negative: str = "drag",
    x: str = "speed",
    unit: str = "m/s",
) -> str:
    """``"thrust is negative (drag) at every swept speed"``, ``"... positive only at 1.00-1.10
    m/s and negative (drag) at the other swept speeds"``, ``"... positive at every ..."``."""
    if runs.all_negative:
        return f"{quantity} is negative ({negative}) at every swept {x}"
    if runs.all_positive:
        return f"{quantity} is positive at every swept {x}"
    if not runs.positive:
        return f"{quantity} is nowhere positive in the {x} sweep"
    where = join([_span(r, unit) for r in runs.positive])
    return (
        f"{quantity} is positive only at {where} and negative ({negative}) at the other swept {x}s"
    )


_INTERVALS = {"wilson": "Wilson", "clopper_pearson": "Clopper-Pearson"}


def probability_phrase(
    event: str, p, lower, upper, *, conf_level: float, method: str | None = None
) -> str:
    """``"P(net lift > 0) = 1.00 (95 % Wilson interval 0.999-1.00)"``; a probability is never
    stated without its interval (``"not available"`` when it has none)."""
    values = (p, lower, upper)
    if any(v is None or not math.isfinite(float(v)) for v in values):
        return f"P({event}) is not available (no interval)"
    name = _INTERVALS.get(method or "", method or "")
    level = fmt(100 * conf_level, 2)
    return (
        f"P({event}) = {fmt(p)} ({level} % {name + ' ' if name else ''}interval "
        f"{fmt(lower)}–{fmt(upper)})"
    )


def point_label(*, method: str | None = None, voltage=None, pitch=None, speed=None) -> str:
    """``"section75, 1.00 V, pitch 6.50 deg, 10.0 m/s"`` (parts given as None are left out)."""
    parts = [] if method is None else [str(method)]
    if voltage is not None:
        parts.append(f"{fmt(voltage)} V")
    if pitch is not None:
        parts.append(f"pitch {fmt(pitch)} deg")
    if speed is not None:
        parts.append(f"{fmt(speed)} m/s")
    return ", ".join(parts)


def taken_at(name: str, wanted: float, got: float, unit: str, *, sampled: str = "sampled") -> str:
    """``""`` when ``got`` is ``wanted`` (to 1e-9 relative), else ``", the sampled speed nearest
    10.0 m/s"``: the clause that says a statistic was taken elsewhere than its row."""
    if ties(float(wanted), float(got), 1e-9):
        return ""
    return f", the {sampled} {name} nearest {fmt(wanted)} {unit}"


ROBUST_P = 0.9
"""Least lower end of the interval of P(success) of a design called robust [1] (choice: nine
in ten draws of the uncertain inputs succeed, with the stated confidence)."""


def bound_phrase(at_bound: Mapping[str, int]) -> str:
    """``"at the bound (the upper bound of voltage and the lower bound of length): the optimum
    lies beyond the box"``; ``at_bound`` maps a variable to -1 (lower bound), 0 (inside) or 1
    (upper); ``""`` when no variable is at a bound."""
    parts = [
        f"the {'upper' if int(v) > 0 else 'lower'} bound of {name.replace('_', ' ')}"
        for name, v in at_bound.items()
        if int(v) != 0
    ]
    if not parts:
        return ""
    return f"at the bound ({join(parts)}): the optimum lies beyond the box"


def validity_phrase(at_limit: bool, limit_deg: float) -> str:
    """``"at the 20.0 deg validity limit of the flapping angle: the optimum lies beyond the
    model's validity"`` or ``""``."""
    if not at_limit:
        return ""
    return (
        f"at the {fmt(limit_deg)} deg validity limit of the flapping angle: the optimum lies "
        "beyond the model's validity"
    )


def robustness_phrase(
    event: str, p, lower, upper, *, conf_level: float, method: str | None = None
) -> str:
    """:func:`probability_phrase` with its verdict: ``"robust"`` when ``lower`` >=
    :data:`ROBUST_P`, ``"not robust"`` when ``upper`` < 0.5 (it fails in most draws, with the
    stated confidence), else ``"not shown to be robust"``."""
    phrase = probability_phrase(event, p, lower, upper, conf_level=conf_level, method=method)
    if "not available" in phrase:
        return phrase
    if float(lower) >= ROBUST_P:
        verdict = "robust"
    elif float(upper) < 0.5:
        verdict = "not robust"
    else:
        verdict = "not shown to be robust"
    return f"{verdict}: {phrase}"


def about_zero(value: float, scale: float, rtol: float = TIE_RTOL) -> bool:
    """Whether ``|value|`` is at most ``rtol`` of ``|scale|`` (zero at the report's precision,
    relative to the quantity's range)."""
    return abs(float(value)) <= rtol * abs(float(scale))


def thrust_phrase(thrust: float, *, shown: str) -> str:
    """``"thrust is negative (drag, -0.631 mN): towed, not self-propelled"`` or ``"thrust is
    positive (0.1 mN): self-propelled"``; ``shown`` is the formatted thrust."""
    if not math.isfinite(float(thrust)):
        return "thrust is not available"
    if thrust < 0:
        return f"thrust is negative (drag, {shown}): towed, not self-propelled"
    if thrust == 0:
        return f"thrust is zero ({shown}): at the edge of self-propulsion"
    return f"thrust is positive ({shown}): self-propelled"


def scale_bias_phrase(rho, rho_se, *, model: str, reference: str) -> str:
    """What the fitted scale ``reference ≈ rho model + ...`` says of ``model``: ``"strip theory
    larger in magnitude by 8.70 % (rho = 0.920 ± 0.0040)"``, ``"... smaller in magnitude by
    ..."``, or ``"no scale bias ... measurable (rho = 0.998 ± 0.0040, within 2.0 standard
    errors of 1)"``. ``0 < rho < 1`` means ``|model| = |reference| / rho`` before the offset and
    the discrepancy, whatever the sign of the values (a drag, thrust < 0, is "larger in
    magnitude", never "higher")."""
    if rho is None or rho_se is None or not (math.isfinite(rho) and math.isfinite(rho_se)):
        return f"no scale of the {model} against the {reference} available"
    shown = f"rho = {fmt(rho)} ± {fmt(rho_se, 2)}"
    if abs(rho - 1.0) <= BIAS_STANDARD_ERRORS * rho_se or rho <= 0:
        if rho <= 0:
            return f"the {model} does not scale to the {reference} ({shown})"
        n = fmt(BIAS_STANDARD_ERRORS, 2)
        return f"no scale bias of the {model} measurable ({shown}, within {n} standard errors of 1)"
    side = "larger" if rho < 1 else "smaller"
    return f"{model} {side} in magnitude by {fmt(100 * abs(1 / rho - 1))} % ({shown})"


def plural(n: int, noun: str, many: str | None = None) -> str:
    """``"1 cycle"``, ``"2 cycles"``, ``"0 cycles"``; ``many`` for an irregular plural."""
    n = int(n)
    return f"{n:,} {noun if n == 1 else (many or noun + 's')}"


def largest_probability_phrase(event: str, values, over: str) -> str:
    """``"P(success) is at most 0.00200 over the front"``, or, when every value is 0, ``"no
    draw succeeded: P(success) is 0 at every design of the front"`` (``over`` names the set:
    ``"the front"``); ``"P(success) is not available"`` without a finite value."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return f"P({event}) is not available over {over}"
    top = float(v.max())
    if top == 0:
        return f"P({event}) is 0 at every design of {over}: no draw succeeded"
    return f"P({event}) is at most {fmt(top)} over {over}"


COVERAGE_MET = "coverage met"
"""The verdict of :func:`coverage_verdict` for a coverage inside the range."""


def coverage_verdict(coverage, n_test: int | None = None) -> str:
    """The one criterion of the report for the held-out coverage of central 90 % intervals:
    ``"coverage met"`` inside :data:`~ipmc.analysis.surrogate.auditing.COVERAGE_90_RANGE`
    (0.85-0.95: a calibrated interval covers about 90 % of the points), ``"intervals too
    narrow (below 0.85)"``, ``"intervals too wide (above 0.95)"``, or ``"not scored"`` without
    a held-out point or a finite coverage."""
    lo, hi = COVERAGE_90_RANGE
    if coverage is None or (n_test is not None and int(n_test) <= 0):
        return "not scored"
    c = float(coverage)
    if not math.isfinite(c):
        return "not scored"
    if c < lo:
        return f"intervals too narrow (below {fmt(lo, 2)})"
    if c > hi:
        return f"intervals too wide (above {fmt(hi, 2)})"
    return COVERAGE_MET


def design_answer_phrase(
    *,
    ran: bool,
    n_runs: int,
    limit_deg: float,
    verified: Sequence[Mapping[str, float]],
    closest: Mapping[str, float] | None,
    binding: str,
    where: str = "",
) -> str:
    """The design answer at UVLM level in one sentence.

    ``verified``: the verified front's designs (direct UVLM ``thrust`` [mN], ``net_lift``
    [gf], ``power`` [mW]); a design counts only when its direct thrust >= 0 and net lift > 0
    (re-checked here). ``closest``: the same keys for the design that comes closest (when none
    flies), ``where`` its description, ``binding`` the constraint that binds it.
    """
    if not ran:
        return (
            "No UVLM-level design search was run: the design answer below is the strip model's "
            "screening alone, which no direct UVLM run has verified."
        )
    limit = f"{fmt(limit_deg)} deg"
    flying = [v for v in verified if v["thrust"] >= 0 and v["net_lift"] > 0]
    if flying:
        best = max(flying, key=lambda v: v["net_lift"])
        return (
            f"{len(flying)} design{'s' if len(flying) > 1 else ''} verified by direct UVLM runs "
            f"fl{'y' if len(flying) > 1 else 'ies'} on {'their' if len(flying) > 1 else 'its'} "
            f"own thrust inside the design box and the {limit} flapping-angle limit "
            f"({n_runs} UVLM runs); the one with the most net lift lifts {fmt(best['net_lift'])} "
            f"gf (pair) for {fmt(best['power'])} mW with a thrust of {fmt(best['thrust'])} mN."
        )
    out = (
        f"No design verified by direct UVLM runs flies on its own thrust inside the design box "
        f"and the {limit} flapping-angle limit ({n_runs} UVLM runs of the multi-fidelity search)"
    )
    if closest is None:
        return out + "."
    lift = closest["net_lift"]
    lifts = "lifts" if lift > 0 else "does not lift"
    return (
        f"{out}: the closest{', ' + where if where else ''}, "
        f"{thrust_phrase(closest['thrust'], shown=fmt(closest['thrust']) + ' mN')}, and "
        f"{lifts} its weight (net lift of the pair {fmt(lift)} gf); the binding constraint is "
        f"{binding}."
    )
