"""Whether f and g describe a plant the law can control over the whole operating region and
the parameter ranges, not only at their corners: f finite, g of one sign and away from zero,
and for expressions every denominator away from zero, every log's argument positive, every
root's base non-negative and every tan away from its poles.

The samples are a grid over the states and the parameters (an odd number of points per
axis, so the corners and the centre are on it, as many as GRID_POINTS allows: 4,095 along
one axis, 63 along each of two, 3 along each of eight; a parameter's nominal value is added
to its axis), beside EXTRA_POINTS of a Halton sequence in between; where three points per
axis would be too many, the centre, the lines through it along each axis, random corners and
the Halton points. Each check is one vectorised call of numpy code on all samples, then a
pattern search from the samples nearest to zero (along each axis, the window shrinking
eightfold when no point on it is lower) finds a zero between the samples (g = (x1 - 0.3)**2
and 1/(x1 - 0.3) are finite on every sample). A sign change is reported with the two nearest
samples of opposite sign. Everything is deterministic; a library plant takes milliseconds
(8 to 52 ms, 3,300 to 9,800 samples).
"""
from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from host_sim.plant.expressions import short

GRID_POINTS = 4096     # the grid when the axes allow an odd number >= 3 of points each
MAX_GRID = 20_000      # beyond this (more than 9 axes that vary), no full grid
EXTRA_POINTS = 1024    # Halton points beside the grid (two or more axes that vary)
NEAR_ZERO = 1e-6       # |v| below this fraction of the largest |v| counts as reaching zero
LINE = 33              # points along each axis in one step of the search
SEARCH_STEPS = 200
CHECK_SECONDS = 5.0    # the whole check of an expression plant (the library's: 8 to 52 ms)

Fn = Callable[[list[np.ndarray]], np.ndarray]  # one array per axis -> values, like the axes


@dataclass(frozen=True)
class Space:
    """The operating region and the parameter ranges: an axis per state, then per parameter."""

    names: tuple[str, ...]
    lo: np.ndarray
    hi: np.ndarray
    axes: tuple[np.ndarray, ...]

    def at(self, point: np.ndarray, shown: Sequence[int]) -> str:
        """'x1=0.3, m=0.1': the coordinates shown of a point, zero where it is zero to
        rounding."""
        out = []
        for i in shown:
            v = float(point[i])
            if abs(v) < 1e-9 * float(self.hi[i] - self.lo[i]):
                v = 0.0
            out.append(f"{self.names[i]}={v:.4g}")
        return ", ".join(out) or "every point"


def make_space(names: Sequence[str], boxes: Sequence[tuple[float, float, Sequence[float]]]
               ) -> Space:
    """A Space from a (low, high, values that must be samples) per axis."""
    lo = np.array([b[0] for b in boxes], dtype=float)
    hi = np.array([b[1] for b in boxes], dtype=float)
    varying = int(np.sum(hi > lo))
    k = 3
    while varying and (k + 2) ** varying <= GRID_POINTS:
        k += 2
    axes = []
    for (a, b, extra), width in zip(boxes, hi - lo):
        if width > 0:
            axes.append(np.unique(np.concatenate([np.linspace(a, b, k),
                                                  np.clip(np.asarray(extra, float), a, b)])))
        else:
            axes.append(np.array([a], dtype=float))
    return Space(tuple(names), lo, hi, tuple(axes))


def _halton(n: int, d: int) -> np.ndarray:
    """The first n points of the d-dimensional Halton sequence (radical inverses in the first
    d primes), in [0, 1)^d: scipy.stats.qmc's, without the half second its import takes."""
    primes: list[int] = []
    c = 2
    while len(primes) < d:
        if all(c % p for p in primes):
            primes.append(c)
        c += 1
    out = np.zeros((n, d))
    for j, base in enumerate(primes):
        i = np.arange(1, n + 1)
        f = 1.0
        while np.any(i > 0):
            f /= base
            out[:, j] += f * (i % base)
            i //= base
    return out


def samples(sp: Space) -> np.ndarray:
    """The points every check evaluates, one row each (see the module's docstring)."""
    d = len(sp.axes)
    var = np.flatnonzero(sp.hi > sp.lo)
    centre = 0.5 * (sp.lo + sp.hi)
    if int(np.prod([len(a) for a in sp.axes], dtype=float)) <= MAX_GRID:
        mesh = np.meshgrid(*sp.axes, indexing="ij")
        parts = [np.stack([m.ravel() for m in mesh], axis=1)]
    else:
        rng = np.random.default_rng(0)
        corners = np.where(rng.integers(0, 2, (GRID_POINTS, d)) == 1, sp.hi, sp.lo)
        lines = []
        for i in var:
            line = np.repeat(centre[None, :], len(sp.axes[i]), axis=0)
            line[:, i] = sp.axes[i]
            lines.append(line)
        parts = [centre[None, :], corners, *lines]
    if len(var) >= 2:
        h = np.repeat(sp.lo[None, :], EXTRA_POINTS, axis=0)
        h[:, var] = sp.lo[var] + _halton(EXTRA_POINTS, len(var)) * (sp.hi - sp.lo)[var]
        parts.append(h)
    return np.concatenate(parts)


def evaluate(fn: Fn, pts: np.ndarray) -> np.ndarray:
    """fn on every point, as floats, floating-point warnings silenced (non-finite values are
    what the checks look for)."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        v = fn([pts[:, j] for j in range(pts.shape[1])])
        return np.broadcast_to(np.asarray(v, dtype=float), (len(pts),))


@dataclass(frozen=True)
class Finding:
    """Where a function reaches zero or the wrong sign: kind 'zero', 'sign' (a and b of
    opposite signs), 'near' (|v| below NEAR_ZERO of top) or 'negative'."""

    kind: str
    a: np.ndarray
    va: float
    b: np.ndarray | None = None
    vb: float = 0.0
    top: float = 0.0


def _search(fn: Fn, sp: Space, start: np.ndarray, s: float) -> tuple[np.ndarray, float]:
    """A pattern search for the least s * fn near start: along each axis that varies, LINE
    points over a window one grid step wide each way, the window moving to the least point,
    or shrinking eightfold when none is lower."""
    var = np.flatnonzero(sp.hi > sp.lo)
    best = start.copy()
    bv = float(s * evaluate(fn, best[None, :])[0])
    if not len(var) or not np.isfinite(bv):
        return best, bv
    w = np.array([(sp.hi[i] - sp.lo[i]) / max(len(sp.axes[i]) - 1, 1) for i in var])
    t = np.linspace(-1.0, 1.0, LINE)
    for _ in range(SEARCH_STEPS):
        cand = np.repeat(best[None, :], len(var) * LINE, axis=0)
        for j, i in enumerate(var):
            cand[j * LINE:(j + 1) * LINE, i] = np.clip(best[i] + t * w[j], sp.lo[i], sp.hi[i])
        v = s * evaluate(fn, cand)
        v = np.where(np.isfinite(v), v, np.inf)
        j = int(np.argmin(v))
        if v[j] < bv:
            best, bv = cand[j].copy(), float(v[j])
            if bv <= 0.0:
                break
        else:
            w = w / 8.0
            if np.all(w <= 1e-14 * (sp.hi - sp.lo)[var]):
                break
    return best, bv


def find_zero(fn: Fn, sp: Space, pts: np.ndarray, values: np.ndarray, need: str
              ) -> Finding | None:
    """Where fn is not as needed: 'nonzero' (one sign, away from zero), 'positive' (> 0, away
    from zero) or 'nonnegative' (>= 0). Non-finite values are left to the finite check."""
    ok = np.isfinite(values)
    if not ok.any():
        return None
    p, v = pts[ok], values[ok]
    top = float(np.max(np.abs(v)))
    if need == "nonzero" and (v == 0).any():
        return Finding("zero", p[int(np.argmax(v == 0))], 0.0)
    if need != "nonzero" and (v < 0).any():
        i = int(np.argmin(v))
        return Finding("negative", p[i], float(v[i]))
    if need == "positive" and (v == 0).any():
        return Finding("zero", p[int(np.argmax(v == 0))], 0.0)
    if need == "nonzero" and (v > 0).any() and (v < 0).any():
        pos, neg = np.flatnonzero(v > 0), np.flatnonzero(v < 0)
        few, many = (pos, neg) if len(pos) <= len(neg) else (neg, pos)
        i = few[int(np.argmin(np.abs(v[few])))]
        scale = np.where(sp.hi > sp.lo, sp.hi - sp.lo, 1.0)
        j = many[int(np.argmin(np.sum(((p[many] - p[i]) / scale) ** 2, axis=1)))]
        return Finding("sign", p[i], float(v[i]), p[j], float(v[j]))
    s = 1.0 if need != "nonzero" or v[0] > 0 else -1.0
    for i in np.argsort(s * v)[:3]:
        best, bv = _search(fn, sp, p[i], s)
        if bv < 0.0:
            if need == "nonzero":
                return Finding("sign", best, s * bv, p[i], float(v[i]))
            return Finding("negative", best, bv)
        if need != "nonnegative":
            if bv == 0.0:
                return Finding("zero", best, 0.0)
            if bv < NEAR_ZERO * top:
                return Finding("near", best, s * bv, top=top)
    return None


@dataclass(frozen=True)
class Hazard:
    """A term that must stay in its domain for f or g to be defined: which ('f' or 'g'),
    kind (a key of KINDS), the term and where it stands as text, the term's function and
    the axes its messages show."""

    which: str
    kind: str
    term: str
    outer: str
    fn: Fn
    shown: tuple[int, ...]
    axis: int | None = None  # the term is this axis's state or parameter itself


def first_not_finite(values: np.ndarray) -> int | None:
    """The index of the first value that is not finite, or None."""
    bad = ~np.isfinite(values)
    return int(np.argmax(bad)) if bad.any() else None


KINDS = {  # a hazard's kind: how a message says it, what find_zero needs of its term
    "divides": ("divides by {t}, which", "nonzero"),
    "log": ("takes the log of {t}, which", "positive"),
    "root": ("takes {o}, whose base {t}", "nonnegative"),
    "tan": ("takes {o}, whose {t}", "nonzero"),
}


def _phrase(fd: Finding, sp: Space, shown: tuple[int, ...]) -> str:
    """What a hazard's term does wrong, and where."""
    if fd.kind == "zero":
        return f"is 0 at {sp.at(fd.a, shown)}"
    if fd.kind == "negative":
        return f"is negative: {fd.va:.4g} at {sp.at(fd.a, shown)}"
    if fd.kind == "sign":
        assert fd.b is not None
        return (f"changes sign inside the region: {fd.va:.4g} at {sp.at(fd.a, shown)} but "
                f"{fd.vb:.4g} at {sp.at(fd.b, shown)}")
    return (f"comes within {abs(fd.va):.2g} of 0 at {sp.at(fd.a, shown)} (below "
            f"{NEAR_ZERO:g} of its largest magnitude, {fd.top:.4g})")


def _g_evidence(fd: Finding, sp: Space, shown: tuple[int, ...]) -> str:
    """Where g changes sign or reaches 0, by the names of the states and parameters."""
    if fd.kind == "zero":
        return f"g({sp.at(fd.a, shown)}) = 0"
    if fd.kind == "sign":
        assert fd.b is not None
        return f"g({sp.at(fd.a, shown)}) = {fd.va:.4g} but g({sp.at(fd.b, shown)}) = {fd.vb:.4g}"
    return (f"|g({sp.at(fd.a, shown)})| = {abs(fd.va):.2g}, below {NEAR_ZERO:g} of its "
            f"largest magnitude, {fd.top:.4g}")


def check(sp: Space, pts: np.ndarray, where: dict[str, str], fns: dict[str, Fn],
          shown: dict[str, tuple[int, ...]],
          hazards: Sequence[Hazard]) -> None:
    """The hazards, then f and g finite, then g of one sign and away from zero, on the
    points pts of sp (ValueError naming where[f or g], the term and the point otherwise)."""
    for h in hazards:
        text, need = KINDS[h.kind]
        fd = None
        if h.axis is not None and sp.lo[h.axis] < 0.0 < sp.hi[h.axis] and need != "nonnegative":
            zero = 0.5 * (sp.lo + sp.hi)  # a state or parameter whose range holds 0: say so
            zero[h.axis] = 0.0
            fd = Finding("zero", zero, 0.0)
        fd = fd or find_zero(h.fn, sp, pts, evaluate(h.fn, pts), need)
        if fd is not None:
            what = text.format(t=short(h.term), o=short(h.outer))
            raise ValueError(f"{where[h.which]}: {h.which} {what} {_phrase(fd, sp, h.shown)}")
    values = {}
    for which in ("f", "g"):
        values[which] = v = evaluate(fns[which], pts)
        bad = first_not_finite(v)
        if bad is not None:
            raise ValueError(f"{where[which]}: {which} is not finite ({v[bad]}) at "
                             f"{sp.at(pts[bad], shown[which])}")
    fd = find_zero(fns["g"], sp, pts, values["g"], "nonzero")
    if fd is not None:
        raise ValueError(f"{where['g']}: g changes sign or reaches 0 inside the region: "
                         f"{_g_evidence(fd, sp, shown['g'])}; the law needs g of one sign "
                         "with |g| >= g_m > 0 (A1): narrow the region or the ranges")
