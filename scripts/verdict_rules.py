"""The verdict rules of scripts/paper_claims.py: pure functions of a curve v(J).

Each takes the stiffnesses ``j`` [N·m/rad] and the values ``v`` of one quantity and returns a
:class:`Verdict` (``yes`` / ``partly`` / ``no`` and the numbers that justify it). NumPy only; the
tests import this file by path (tests/unit/test_paper_claims.py).

Verdict rules
-------------
A statement is one or more *parts* (one quantity, one pattern, an optional J range). Each part
gets ``yes`` / ``partly`` / ``no``; the statement is ``yes`` if every part is ``yes``, ``no`` if
every part is ``no``, else ``partly``. Monotone patterns are evaluated on the 10-step grid,
turning points on the 1-step grid. For a curve v(J) over the part's J range, R = max v − min v
is its range and M = max |v| its magnitude.

* **shape** (used by every description). v is *unchanged* if R ≤ ``FLAT_TOL`` · M (5 %).
  Otherwise its turning points are the pivots of a zigzag with reversal threshold
  ``REVERSAL_TOL`` · R (5 %): a running maximum (minimum) becomes a turning point once v has
  fallen (risen) from it by more than that. No turning point → v *rises* or *falls*
  (monotone within the tolerance); otherwise "rises then falls", "falls then rises", ….
* **increases** (decreases mirrored): ``yes`` if v rises (monotone); ``no`` if v is unchanged
  or falls; ``partly`` if v is not monotone and either its first move or its net change
  v(end) − v(start) (beyond ``REVERSAL_TOL`` · R) is upward.
* **unchanged**: ``yes`` if R ≤ ``FLAT_TOL`` · M, ``partly`` if R ≤ ``PARTLY_FLAT_TOL`` · M
  (20 %), else ``no``.
* **falls then rises near J1** (rises then falls mirrored), on the 1-step grid: J* = argmin v.
  The shape holds if J* is interior and v falls to it and rises after it by more than
  ``TURN_TOL`` · |v(J*)| each (0.1 %: a 0.1 % energy saving counts). ``yes`` if the shape holds
  and J1 / ``LOCATION_FACTOR`` ≤ J* ≤ J1 · ``LOCATION_FACTOR`` (factor 2), ``partly`` if the
  shape holds elsewhere, ``no`` without the shape.
* **≈ 0 above J2** (J2 = 1000 for "tends to zero"): ``yes`` if max |v(J ≥ J2)| ≤ ``ZERO_TOL`` · M
  (10 %), else ``no``. **≈ 0 at J = 0**: the same with |v(0)|.
* **levels off above J2**: ``yes`` if the range of v over J ≥ J2 is ≤ ``SETTLE_TOL`` · R (10 %
  of the whole curve's range), else ``no``.
* **accelerates above J2**: ``yes`` if the mean slope (v(end) − v(J2)) / (end − J2) is positive
  and larger than the mean slope (v(J2) − v(0)) / J2 below it, else ``no``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

# the verdict rules' tolerances (module docstring); our choices, not the paper's
FLAT_TOL = 0.05  # unchanged: range ≤ 5 % of max |v|
PARTLY_FLAT_TOL = 0.20  # "unchanged" partly: range ≤ 20 % of max |v|
REVERSAL_TOL = 0.05  # a turning point: a reversal > 5 % of the range
TURN_TOL = 1e-3  # falls then rises: fall and rise > 0.1 % of |v(J*)|
LOCATION_FACTOR = 2.0  # a turning point "near J1": within J1 / 2 … 2 J1
ZERO_TOL = 0.10  # ≈ 0: ≤ 10 % of max |v|
SETTLE_TOL = 0.10  # levels off: range above J2 ≤ 10 % of the whole range
MAX_LISTED_TURNS = 2  # more turning points are summarized (their count, max and min)

VERDICTS = ("yes", "partly", "no")
PATTERNS = ("increases", "decreases", "unchanged", "falls_then_rises", "rises_then_falls", "zero_above",
            "zero_at_start", "levels_off_above", "accelerates_above")


# ---------------------------------------------------------------------------- verdict rules


@dataclass(frozen=True)
class Verdict:
    """One part's (or one statement's) verdict and the numbers that justify it."""

    verdict: str
    text: str
    turning: float | None = None  # J of the turning point, where the pattern has one


def fmt_value(x: float, fmt: str) -> str:
    s = format(float(x), fmt)
    return "0" + s[2:] if s.startswith("-0") and float(s) == 0.0 else s.replace("-", "−")


def jstr(j: float) -> str:
    return f"{j:g}"


def zigzag(v: np.ndarray, threshold: float) -> list[int]:
    """Indices of the turning points of ``v``: the start, every pivot, the end.

    Until ``v`` has moved more than ``threshold`` from its start the direction is open; then a
    running maximum (minimum) becomes a pivot once ``v`` has fallen (risen) from it by more than
    ``threshold``.

    >>> zigzag(np.array([0.0, 2.0, 1.0, 3.0]), 0.5)
    [0, 1, 2, 3]
    >>> zigzag(np.array([0.0, 2.0, 1.8, 3.0]), 0.5)
    [0, 3]
    """
    v = np.asarray(v, dtype=float)
    pivots, direction, ext = [0], 0, 0
    for k in range(1, len(v)):
        if direction == 0:
            if abs(v[k] - v[0]) > threshold:
                direction, ext = (1 if v[k] > v[0] else -1), k
        elif direction * (v[k] - v[ext]) > 0:
            ext = k
        elif direction * (v[ext] - v[k]) > threshold:
            pivots.append(ext)
            direction, ext = -direction, k
    if pivots[-1] != len(v) - 1:
        pivots.append(len(v) - 1)
    return pivots


@dataclass(frozen=True)
class Shape:
    name: str  # "unchanged", "rises", "falls", "rises then falls", ...
    pivots: tuple[int, ...]  # start, turning points, end
    first: int  # +1 / −1: direction of the first move, 0 if unchanged


def shape(v: np.ndarray) -> Shape:
    """The curve's shape by the rules of the module docstring."""
    v = np.asarray(v, dtype=float)
    rng, mag = float(v.max() - v.min()), float(np.abs(v).max())
    if rng <= FLAT_TOL * mag or rng == 0.0:
        return Shape("unchanged", (0, len(v) - 1), 0)
    piv = zigzag(v, REVERSAL_TOL * rng)
    moves = ["rises" if v[b] > v[a] else "falls" for a, b in zip(piv[:-1], piv[1:])]
    return Shape(" then ".join(moves), tuple(piv), 1 if moves[0] == "rises" else -1)


def describe(j: np.ndarray, v: np.ndarray, fmt: str, unit: str, sh: Shape | None = None) -> str:
    """``"rises then falls (a → p at J → b unit)"``: the shape and the values at its pivots.

    With more than :data:`MAX_LISTED_TURNS` turning points only the first move, their number and
    the curve's interior maximum and minimum (in J order) are given.
    """
    sh = shape(v) if sh is None else sh
    inner = list(sh.pivots[1:-1])
    name = sh.name
    if len(inner) > MAX_LISTED_TURNS:
        name = f"{'rises' if sh.first > 0 else 'falls'}, then non-monotone ({len(inner)} turning points)"
        inner = sorted({inner[int(np.argmax(v[inner]))], inner[int(np.argmin(v[inner]))]})
    parts = [fmt_value(v[0], fmt)]
    for k in inner:
        parts.append(f"{fmt_value(v[k], fmt)} at {jstr(j[k])}")
    parts.append(fmt_value(v[-1], fmt))
    return f"{name} ({' → '.join(parts)}{' ' + unit if unit else ''})"


def monotone_verdict(j, v, direction: int, fmt: str = ".2f", unit: str = "") -> Verdict:
    """``increases`` (direction +1) or ``decreases`` (−1) by the rules of the module docstring."""
    j, v = np.asarray(j, float), np.asarray(v, float)
    sh = shape(v)
    text = describe(j, v, fmt, unit, sh)
    if sh.name == "unchanged":
        return Verdict("no", text)
    if len(sh.pivots) == 2:
        return Verdict("yes" if sh.first == direction else "no", text)
    net = direction * (v[-1] - v[0]) > REVERSAL_TOL * float(v.max() - v.min())
    return Verdict("partly" if (sh.first == direction or net) else "no", text)


def unchanged_verdict(j, v, fmt: str = ".2f", unit: str = "") -> Verdict:
    j, v = np.asarray(j, float), np.asarray(v, float)
    rng, mag = float(v.max() - v.min()), float(np.abs(v).max())
    rel = rng / mag if mag > 0 else 0.0
    verdict = "yes" if rel <= FLAT_TOL else "partly" if rel <= PARTLY_FLAT_TOL else "no"
    return Verdict(verdict, f"{describe(j, v, fmt, unit)}, range {100 * rel:.0f} % of max")


def turning_verdict(j, v, kind: str, near: float, fmt: str = ".2f", unit: str = "") -> Verdict:
    """``falls then rises`` (kind ``"min"``) or ``rises then falls`` (``"max"``) near J1 = ``near``."""
    j, v = np.asarray(j, float), np.asarray(v, float)
    s = 1.0 if kind == "min" else -1.0
    k = int(np.argmin(s * v))
    vk = float(v[k])
    sig = TURN_TOL * abs(vk)
    ok = 0 < k < len(v) - 1 and s * (v[0] - vk) > sig and s * (v[-1] - vk) > sig
    word = "minimum" if kind == "min" else "maximum"
    if not ok:
        return Verdict("no", f"no interior {word}: {describe(j, v, fmt, unit)}")
    where = near / LOCATION_FACTOR <= j[k] <= near * LOCATION_FACTOR
    text = (f"{'falls then rises' if kind == 'min' else 'rises then falls'}, {word} at J = {jstr(j[k])} "
            f"({fmt_value(v[0], fmt)} → {fmt_value(vk, fmt)} → {fmt_value(v[-1], fmt)}{' ' + unit if unit else ''})")
    return Verdict("yes" if where else "partly", text, turning=float(j[k]))


def zero_verdict(j, v, above: float, fmt: str = ".2f", unit: str = "") -> Verdict:
    """≈ 0 for J ≥ ``above`` (``above`` = 0 and the range is J = 0 only: ≈ 0 at J = 0)."""
    j, v = np.asarray(j, float), np.asarray(v, float)
    mag = float(np.abs(v).max())
    tail = np.abs(v[j >= above]).max() if np.any(j >= above) else np.nan
    rel = tail / mag if mag > 0 else 0.0
    where = f"above {jstr(above)}" if above < j[-1] else f"at {jstr(j[-1])}"
    return Verdict("yes" if rel <= ZERO_TOL else "no",
                   f"≈ 0 {where}: {fmt_value(tail, fmt)}{' ' + unit if unit else ''} = {100 * rel:.0f} % of max")


def zero_at_start_verdict(j, v, fmt: str = ".2f", unit: str = "") -> Verdict:
    j, v = np.asarray(j, float), np.asarray(v, float)
    mag = float(np.abs(v).max())
    rel = abs(v[0]) / mag if mag > 0 else 0.0
    return Verdict("yes" if rel <= ZERO_TOL else "no",
                   f"at J = 0: {fmt_value(v[0], fmt)}{' ' + unit if unit else ''} = {100 * rel:.0f} % of max")


def levels_off_verdict(j, v, above: float, fmt: str = ".2f", unit: str = "") -> Verdict:
    j, v = np.asarray(j, float), np.asarray(v, float)
    rng = float(v.max() - v.min())
    tail = v[j >= above]
    rel = float(tail.max() - tail.min()) / rng if rng > 0 else 0.0
    return Verdict("yes" if rel <= SETTLE_TOL else "no",
                   f"range above {jstr(above)}: {100 * rel:.0f} % of the whole range")


def accelerates_verdict(j, v, above: float, direction: int, fmt: str = ".2f", unit: str = "") -> Verdict:
    j, v = np.asarray(j, float), np.asarray(v, float)
    k = int(np.argmin(np.abs(j - above)))
    below_slope = direction * (v[k] - v[0]) / (j[k] - j[0])
    above_slope = direction * (v[-1] - v[k]) / (j[-1] - j[k])
    ok = above_slope > 0 and above_slope > below_slope
    per = f"{' ' + unit if unit else ''} per 100 N·m/rad"
    return Verdict("yes" if ok else "no",
                   f"mean slope {fmt_value(100 * below_slope, fmt)} below {jstr(j[k])}, "
                   f"{fmt_value(100 * above_slope, fmt)} above{per}")


def combine(verdicts: Sequence[str]) -> str:
    """``yes`` if all parts are yes, ``no`` if all are no, else ``partly``."""
    if all(v == "yes" for v in verdicts):
        return "yes"
    if all(v == "no" for v in verdicts):
        return "no"
    return "partly"


def read_verdicts(text: str) -> dict[int, tuple[str, str]]:
    """The verdicts of a trend table printed by this script (a saved earlier run)."""
    out = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
        if len(cells) >= 4 and cells[0].isdigit() and cells[2].split(":")[0] in VERDICTS:
            out[int(cells[0])] = (cells[2].split(":")[0], cells[3].split(":")[0])
    return out


def changed_lines(before: dict[int, tuple[str, str]], now: dict[int, tuple[str, str]]) -> list[str]:
    """The rows whose verdicts differ, ``"* **5**: seed partly → yes; SO partly → yes"``."""
    out = []
    for i in sorted(set(before) & set(now)):
        if before[i] != now[i]:
            moves = [f"{name} {b} → {n}" for name, b, n in zip(("seed", "SO"), before[i], now[i]) if b != n]
            out.append(f"* **{i}**: " + "; ".join(moves))
    return out or ["* no verdict changed"]
