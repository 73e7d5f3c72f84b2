"""The paper's 22 trend statements (Luo et al. 2022, §3.2–3.6) as data, evaluated on a sweep.

Prints, in markdown ready to paste into docs/sweep.md, the results of the default calibration
(``calibrate(load_gait())``, seed 0, compliant tendon) or of the paper's model
(``--anatomy paper``): the energy table, the optimum lines, the muscles' J = 0 activity, and
the trend table ``| # | paper | seed | static opt. |`` (plus "Why" for the paper's model) with a
verdict computed by the rules below. A calibration change needs only a re-run and a paste.

Run: ``python scripts/paper_claims.py [--anatomy paper] [--detail]`` (≈ 8 s per anatomy on a
2-core machine: one calibration, then sweeps on 0:10:1000 and 0:1:1000 N·m/rad in both
redistribution modes). ``--detail`` also prints every quantity at J = 0, 100, 200, 600, 1000.
``scripts/sweep_doc_numbers.py`` imports this module for the other numbers of docs/sweep.md.

Quantities
----------
Window means over inclusive windows of the ``cycle`` coordinate (% of the gait cycle), like
``redistribution.mdc_window_mean``: 35–65 % (the paper's), 15–65 % (rectus femoris force),
35–60 % (gluteus maximus / hamstrings forces), 55–65 % (iliopsoas power), 60–85 % (rectus
femoris power). Moments are flexion-positive; extensor moments are shown as **extension**
(−moment), so the paper's "the extensor moment increases" is a rising curve. Powers are MTU
powers. Works are per cycle; Σ|work| is the sum over the muscles of positive − negative work.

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

The "Why" column of the paper's model is interpretation, written by hand for the verdicts in
:data:`WHY_PAPER`; when a computed verdict differs from the one a text was written for, the
cell says so, and the text must be re-checked.
"""

from __future__ import annotations

import datetime
import subprocess
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

IL, RF, GM, HA = "iliopsoas", "rectus_femoris", "gluteus_maximus", "hamstrings"
SHORT = {IL: "IL", RF: "RF", GM: "GM", HA: "HA"}
TABLE_J = (0, 50, 100, 200, 300, 500, 700, 1000)
DETAIL_J = (0, 100, 200, 600, 1000)
COARSE_STEP, FINE_STEP, J_MAX = 10.0, 1.0, 1000.0
MODES = ("seed", "static_optimization")

FLAT_TOL = 0.05
PARTLY_FLAT_TOL = 0.20
REVERSAL_TOL = 0.05
TURN_TOL = 1e-3
LOCATION_FACTOR = 2.0
ZERO_TOL = 0.10
SETTLE_TOL = 0.10
MAX_LISTED_TURNS = 2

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


def _jstr(j: float) -> str:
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
        parts.append(f"{fmt_value(v[k], fmt)} at {_jstr(j[k])}")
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
    text = (f"{'falls then rises' if kind == 'min' else 'rises then falls'}, {word} at J = {_jstr(j[k])} "
            f"({fmt_value(v[0], fmt)} → {fmt_value(vk, fmt)} → {fmt_value(v[-1], fmt)}{' ' + unit if unit else ''})")
    return Verdict("yes" if where else "partly", text, turning=float(j[k]))


def zero_verdict(j, v, above: float, fmt: str = ".2f", unit: str = "") -> Verdict:
    """≈ 0 for J ≥ ``above`` (``above`` = 0 and the range is J = 0 only: ≈ 0 at J = 0)."""
    j, v = np.asarray(j, float), np.asarray(v, float)
    mag = float(np.abs(v).max())
    tail = np.abs(v[j >= above]).max() if np.any(j >= above) else np.nan
    rel = tail / mag if mag > 0 else 0.0
    where = f"above {_jstr(above)}" if above < j[-1] else f"at {_jstr(j[-1])}"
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
                   f"range above {_jstr(above)}: {100 * rel:.0f} % of the whole range")


def accelerates_verdict(j, v, above: float, direction: int, fmt: str = ".2f", unit: str = "") -> Verdict:
    j, v = np.asarray(j, float), np.asarray(v, float)
    k = int(np.argmin(np.abs(j - above)))
    below_slope = direction * (v[k] - v[0]) / (j[k] - j[0])
    above_slope = direction * (v[-1] - v[k]) / (j[-1] - j[k])
    ok = above_slope > 0 and above_slope > below_slope
    per = f"{' ' + unit if unit else ''} per 100 N·m/rad"
    return Verdict("yes" if ok else "no",
                   f"mean slope {fmt_value(100 * below_slope, fmt)} below {_jstr(j[k])}, "
                   f"{fmt_value(100 * above_slope, fmt)} above{per}")


def combine(verdicts: Sequence[str]) -> str:
    """``yes`` if all parts are yes, ``no`` if all are no, else ``partly``."""
    if all(v == "yes" for v in verdicts):
        return "yes"
    if all(v == "no" for v in verdicts):
        return "no"
    return "partly"


# ---------------------------------------------------------------------------- the data


@dataclass(frozen=True)
class Quantity:
    label: str
    unit: str
    fmt: str
    compute: Callable  # (sweep Dataset) -> (K,) ndarray


@dataclass(frozen=True)
class Part:
    """One checkable part of a statement: ``pattern`` of ``quantity`` over J in ``over``."""

    quantity: str
    pattern: str  # one of PATTERNS
    at: float | None = None  # J1 (turning point) or J2 (threshold) of the pattern
    over: tuple[float, float] = (0.0, J_MAX)
    label: str = ""  # prefix in the cell, e.g. "IL"


@dataclass(frozen=True)
class Claim:
    id: int
    section: str
    statement: str
    parts: tuple[Part, ...]


def window(ds, lo, hi):
    cycle = ds["cycle"].values
    return (cycle >= lo) & (cycle <= hi)


def wmean(ds, name, lo, hi, muscle=None):
    """Window mean of a (stiffness, [muscle,] cycle) variable → (K,) over the grid."""
    da = ds[name]
    if muscle is not None:
        da = da.sel(muscle=muscle)
    return da.values[..., window(ds, lo, hi)].mean(axis=-1)


def abs_work(ds, name, muscles=None):
    """Σ over the muscles of (positive − negative) work per cycle [J] → (K,)."""
    da = ds[name]
    if muscles is not None:
        da = da.sel(muscle=muscles)
    return (da.sel(work="positive") - da.sel(work="negative")).sum("muscle").values


QUANTITIES: dict[str, Quantity] = {
    "assistance": Quantity("assistance moment, 35–65 %", "N·m", ".1f",
                           lambda ds: wmean(ds, "assistance_moment", 35, 65)),
    "abs_biological": Quantity("mean |biological moment|, 35–65 %", "N·m", ".1f",
                               lambda ds: np.abs(ds["biological_moment"].values[:, window(ds, 35, 65)]).mean(-1)),
    "flexor": Quantity("flexor moment, 35–65 %", "N·m", ".2f", lambda ds: wmean(ds, "flexor_moment", 35, 65)),
    "extension": Quantity("extensor moment (extension +), 35–65 %", "N·m", ".1f",
                          lambda ds: -wmean(ds, "extensor_moment", 35, 65)),
    **{f"mdc_{m}": Quantity(f"MDC {SHORT[m]}, 35–65 %", "", ".3f",
                            (lambda m: lambda ds: ds["mdc_window_mean"].sel(muscle=m).values)(m))
       for m in (IL, RF, GM, HA)},
    **{f"moment_{m}": Quantity(f"{SHORT[m]} hip moment, 35–65 %", "N·m", ".2f",
                               (lambda m: lambda ds: wmean(ds, "muscle_moment", 35, 65, m))(m)) for m in (IL, RF)},
    **{f"extension_{m}": Quantity(f"{SHORT[m]} hip moment (extension +), 35–65 %", "N·m", ".2f",
                                  (lambda m: lambda ds: -wmean(ds, "muscle_moment", 35, 65, m))(m)) for m in (GM, HA)},
    "force_iliopsoas": Quantity("IL force, 35–65 %", "N", ".0f", lambda ds: wmean(ds, "mtu_force", 35, 65, IL)),
    "force_rectus_femoris": Quantity("RF force, 15–65 %", "N", ".0f", lambda ds: wmean(ds, "mtu_force", 15, 65, RF)),
    **{f"force_{m}": Quantity(f"{SHORT[m]} force, 35–60 %", "N", ".0f",
                              (lambda m: lambda ds: wmean(ds, "mtu_force", 35, 60, m))(m)) for m in (GM, HA)},
    "power_iliopsoas": Quantity("IL MTU power, 55–65 %", "W", ".1f", lambda ds: wmean(ds, "mtu_power", 55, 65, IL)),
    "power_rectus_femoris": Quantity("RF MTU power, 60–85 %", "W", ".1f",
                                     lambda ds: wmean(ds, "mtu_power", 60, 85, RF)),
    **{f"power_{m}": Quantity(f"{SHORT[m]} MTU power, 35–65 %", "W", ".1f",
                              (lambda m: lambda ds: wmean(ds, "mtu_power", 35, 65, m))(m)) for m in (GM, HA)},
    "joint_work": Quantity("positive joint work", "J", ".1f",
                           lambda ds: ds["joint_work"].sel(work="positive").values),
    "mtu_work": Quantity("Σ|MTU work|", "J", ".1f", lambda ds: abs_work(ds, "mtu_work")),
    "fiber_work": Quantity("Σ|fiber work|", "J", ".1f", lambda ds: abs_work(ds, "fiber_work")),
    "tendon_work": Quantity("Σ positive tendon work", "J", ".1f",
                            lambda ds: ds["tendon_work"].sel(work="positive").sum("muscle").values),
    "knee_work": Quantity("Σ|knee work| (RF, HA)", "J", ".1f", lambda ds: abs_work(ds, "knee_work", [RF, HA])),
    "energy": Quantity("total metabolic energy", "J", ".2f", lambda ds: ds["total_metabolic_energy"].values),
}

P = Part
CLAIMS: tuple[Claim, ...] = (
    Claim(1, "§3.2", "assistance moment in 35–65 % grows with J (the paper's \"downward\", extension +)",
          (P("assistance", "increases"),)),
    Claim(2, "§3.2", "biological moment in 35–65 % falls with J below 200 N·m/rad, rises above",
          (P("abs_biological", "falls_then_rises", 200.0),)),
    Claim(3, "§3.2", "total flexor moment in 35–65 % \"increased significantly\" with J",
          (P("flexor", "increases"),)),
    Claim(4, "§3.2", "total extensor moment in 35–65 % increases, markedly above 200 N·m/rad",
          (P("extension", "increases"), P("extension", "accelerates_above", 200.0))),
    Claim(5, "§3.3", "iliopsoas MDC decreases below 200 N·m/rad, stable above 350",
          (P("mdc_iliopsoas", "decreases", over=(0.0, 200.0)), P("mdc_iliopsoas", "levels_off_above", 350.0))),
    Claim(6, "§3.3", "rectus femoris MDC increases below 250 N·m/rad, then decreases to zero",
          (P("mdc_rectus_femoris", "rises_then_falls", 250.0), P("mdc_rectus_femoris", "zero_above", J_MAX))),
    Claim(7, "§3.3", "gluteus maximus MDC increases with J", (P("mdc_gluteus_maximus", "increases"),)),
    Claim(8, "§3.3", "hamstrings MDC decreases with J", (P("mdc_hamstrings", "decreases"),)),
    Claim(9, "§3.4", "iliopsoas and rectus femoris moments in 35–65 % decrease, ≈ 0 above 600 N·m/rad",
          (P("moment_iliopsoas", "decreases", label="IL"), P("moment_iliopsoas", "zero_above", 600.0, label="IL"),
           P("moment_rectus_femoris", "decreases", label="RF"),
           P("moment_rectus_femoris", "zero_above", 600.0, label="RF"))),
    Claim(10, "§3.4", "gluteus maximus and hamstrings moments in 35–65 % increase",
          (P("extension_gluteus_maximus", "increases", label="GM"),
           P("extension_hamstrings", "increases", label="HA"))),
    Claim(11, "§3.5", "iliopsoas force in 35–65 % decreases", (P("force_iliopsoas", "decreases"),)),
    Claim(12, "§3.5", "rectus femoris force in 15–65 % decreases", (P("force_rectus_femoris", "decreases"),)),
    Claim(13, "§3.5", "gluteus maximus and hamstrings forces in 35–60 % increase",
          (P("force_gluteus_maximus", "increases", label="GM"), P("force_hamstrings", "increases", label="HA"))),
    Claim(14, "§3.6", "iliopsoas power in 55–65 % increases with J", (P("power_iliopsoas", "increases"),)),
    Claim(15, "§3.6", "rectus femoris power in 60–85 % decreases and tends to 0",
          (P("power_rectus_femoris", "decreases"), P("power_rectus_femoris", "zero_above", J_MAX))),
    Claim(16, "§3.6", "gluteus maximus power in 35–65 % increases", (P("power_gluteus_maximus", "increases"),)),
    Claim(17, "§3.6", "hamstrings power in 35–65 % increases, 0 at J = 0",
          (P("power_hamstrings", "increases"), P("power_hamstrings", "zero_at_start"))),
    Claim(18, "§3.6", "joint mechanical work decreases with J", (P("joint_work", "decreases"),)),
    Claim(19, "§3.6", "MTU work falls below 200 N·m/rad; above, MTU and fiber work rise",
          (P("mtu_work", "falls_then_rises", 200.0, label="MTU"),
           P("fiber_work", "increases", over=(200.0, J_MAX), label="fiber ≥ 200"))),
    Claim(20, "§3.6", "tendon work does not change with J", (P("tendon_work", "unchanged"),)),
    Claim(21, "§3.6", "knee work decreases with J", (P("knee_work", "decreases"),)),
    Claim(22, "§3, abstract", "metabolic energy has its turning point near 200 N·m/rad",
          (P("energy", "falls_then_rises", 200.0),)),
)

#: Why, on the paper's model: id -> ((seed, SO) verdicts the text was written for, text).
#: Interpretation, checked against the numbers of 2026-12-16 (docs/sweep.md); the table marks a
#: text whose verdicts have changed since.
WHY_PAPER: dict[int, tuple[tuple[str, str], str]] = {
    1: (("yes", "yes"), "M_J = J·max(θe − δ, 0): linear in J, engaged only while the hip is extended (35–67 % GC)"),
    2: (("partly", "partly"), "biological = target − M_J (mode independent); its magnitude is least where M_J matches "
        "the late-stance flexion demand (peak 33 N·m, hip extended 0.31 rad): 86 N·m/rad here, ≈ 200 in the "
        "paper (a larger demand)"),
    3: (("no", "no"), "the spring replaces flexor moment, down to the flexors' passive moment (a = 0 is the "
        "floor); in SO the flexors are at a = 0 in 35–65 % already at J = 0, so nothing changes. The paper's "
        "sentence probably uses its extension-positive sign"),
    4: (("partly", "partly"), "the extensors resist the over-assistance; above 200 N·m/rad the growth slows instead "
        "of speeding up, because they approach their limit (seed: the iteration's a = 1 force, SO: a ≤ 1 in the "
        "QP) and the rest is shortfall"),
    5: (("yes", "yes"), "the iliopsoas' share falls as the extensors' moment grows, and levels off at its passive "
        "moment's share"),
    6: (("no", "no"), "rectus femoris carries most of the window's flexion at J = 0, mostly passive (its fiber "
        "is stretched to ≈ 1.3 l0; a ≈ 0.01 in seed, 0 in SO), so there is no initial rise; the passive moment "
        "stays, so the MDC tends to a floor, not 0"),
    7: (("yes", "yes"), "the extensors take the resistance, the gluteus maximus most of it"),
    8: (("no", "no"), "both extensors resist the spring, so the hamstrings' share grows too (seed: up to "
        "≈ 400 N·m/rad, then jagged, see 10; SO: min Σa² recruits both)"),
    9: (("partly", "no"), "the flexors keep their passive moment: seed unloads only the active part (both "
        "fall to a floor well above 0); in SO they are at a = 0 from J = 0 and do not change"),
    10: (("partly", "yes"), "seed: the hamstrings' moment rises to ≈ 400 N·m/rad, then jags (drops of up to 17 % "
         "from one grid stiffness to the next): the seed iteration's conservative a = 1 force depends on its "
         "path (\"Mode seed\"); at 1000 N·m/rad the hamstrings' activation is at most 0.87 at the samples with a "
         "shortfall. SO: both rise"),
    11: (("yes", "no"), "seed unloads the iliopsoas to its passive force; in SO it is passive from J = 0"),
    12: (("yes", "no"), "as 11, for the rectus femoris"),
    13: (("partly", "yes"), "as 10: in seed both forces flatten or jag where the extensors reach the iteration's "
         "a = 1 force"),
    14: (("no", "no"), "the iliopsoas' force falls to (seed) or stays at (SO) its passive value, so its power in "
         "55–65 % falls or stays"),
    15: (("no", "no"), "the spring is engaged only while δ < 0 (35–67 % GC): most of 60–85 % is unassisted "
         "swing, where the redistribution changes nothing"),
    16: (("partly", "no"), "more force while the fiber lengthens (the hip flexes again from 54 % GC): more power in "
         "magnitude, but eccentric (negative); seed first gains a little positive power (to ≈ 110 N·m/rad)"),
    17: (("partly", "yes"), "the power follows the hamstrings' force (seed: jagged above ≈ 400 N·m/rad, see 10); "
         "not 0 at J = 0 in seed (active hamstrings in the calibration); SO is at 9 % of its maximum there, "
         "just inside the 10 % rule"),
    18: (("partly", "partly"), "net = measured (∮M_J dδ = 0); the positive and negative parts fall while the "
         "spring takes over, then grow with the over-assistance"),
    19: (("partly", "partly"), "the MTU work falls only while the seed rule unloads active flexors (small J); SO "
         "has no active flexor to unload, so it rises from J = 0; above 200 the extensors' work grows in both "
         "(seed: jagged, see 10)"),
    20: (("no", "no"), "with a compliant tendon the stored energy grows with the force (net 0 always); the "
         "paper gives no tendon model (docs/science.md)"),
    21: (("no", "no"), "the hamstrings' knee work grows with their force, the rectus femoris' (passive) stays"),
    22: (("partly", "no"), "see \"Why so low\" above: the optimum is where the spring replaces the flexors' "
         "active moment, a small fraction of the late-stance demand"),
}


# ---------------------------------------------------------------------------- evaluation


def evaluate_part(part: Part, coarse, fine) -> Verdict:
    """One part on a sweep pair (10-step ``coarse``, 1-step ``fine``)."""
    q = QUANTITIES[part.quantity]
    ds = fine if part.pattern in ("falls_then_rises", "rises_then_falls") else coarse
    j = ds["stiffness"].values.astype(float)
    sel = (j >= part.over[0]) & (j <= part.over[1])
    j, v = j[sel], np.asarray(q.compute(ds), dtype=float)[sel]
    kw = {"fmt": q.fmt, "unit": q.unit}
    p = part.pattern
    if p in ("increases", "decreases"):
        return monotone_verdict(j, v, 1 if p == "increases" else -1, **kw)
    if p == "unchanged":
        return unchanged_verdict(j, v, **kw)
    if p in ("falls_then_rises", "rises_then_falls"):
        return turning_verdict(j, v, "min" if p == "falls_then_rises" else "max", part.at, **kw)
    if p == "zero_above":
        return zero_verdict(j, v, part.at, **kw)
    if p == "zero_at_start":
        return zero_at_start_verdict(j, v, **kw)
    if p == "levels_off_above":
        return levels_off_verdict(j, v, part.at, **kw)
    if p == "accelerates_above":
        return accelerates_verdict(j, v, part.at, 1, **kw)
    raise ValueError(f"unknown pattern {p!r}")


def evaluate_claim(claim: Claim, coarse, fine) -> Verdict:
    """The statement's verdict (:func:`combine`) and its cell text."""
    results = [evaluate_part(p, coarse, fine) for p in claim.parts]
    verdict = combine([r.verdict for r in results])
    if len(results) == 1:
        return Verdict(verdict, f"{verdict}: {results[0].text}", results[0].turning)
    cells = [f"{p.label + ' ' if p.label else ''}{r.text} [{r.verdict}]" for p, r in zip(claim.parts, results)]
    return Verdict(verdict, f"{verdict}: " + "; ".join(cells))


@dataclass(frozen=True)
class Run:
    anatomy: str
    calibration: object
    coarse: dict  # mode -> sweep Dataset on 0:10:1000
    fine: dict  # mode -> sweep Dataset on 0:1:1000


def run(anatomy: str = "subject") -> Run:
    """The default calibration of ``anatomy`` and its four sweeps."""
    from exotendon import calibrate, load_gait, sweep
    from exotendon.calibration import ModelSettings

    cal = calibrate(load_gait(), model=ModelSettings(anatomy=anatomy))
    coarse_j = np.arange(0.0, J_MAX + COARSE_STEP, COARSE_STEP)
    fine_j = np.arange(0.0, J_MAX + FINE_STEP, FINE_STEP)
    coarse = {m: sweep(cal, coarse_j, redistribution=m) for m in MODES}
    fine = {m: sweep(cal, fine_j, redistribution=m) for m in MODES}
    return Run(anatomy, cal, coarse, fine)


def commit() -> str:
    try:
        root = Path(__file__).resolve().parents[1]
        out = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, check=True)
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def stamp() -> str:
    now = datetime.datetime.now(datetime.timezone.utc)
    return f"{now:%Y-%m-%d %H:%M} UTC at commit {commit()}"


def at(ds, values, j):
    return float(np.asarray(values)[int(np.flatnonzero(ds["stiffness"].values == j)[0])])


# ---------------------------------------------------------------------------- markdown


def energy_table(r: Run) -> list[str]:
    lines = ["| J [N·m/rad] | " + " | ".join(f"{j}" for j in TABLE_J) + " |",
             "|---" * (len(TABLE_J) + 1) + "|"]
    for mode, ds in r.coarse.items():
        e = ds["total_metabolic_energy"].values
        lines.append(f"| {mode.replace('_', ' ')} | " + " | ".join(f"{at(ds, e, j):.2f}" for j in TABLE_J) + " |")
    return lines


def optimum_lines(r: Run) -> list[str]:
    out = []
    for mode in MODES:
        ds, f = r.coarse[mode], r.fine[mode]
        opt, fo = ds["optimal_stiffness"], f["optimal_stiffness"]
        e0 = float(ds["total_metabolic_energy"].values[0])
        e_opt = float(opt.attrs["metabolic_energy"])
        fe = f["total_metabolic_energy"].values
        below = f["stiffness"].values[fe < fe[0]]
        name = mode.replace("_", " ")
        feas = 100 * float(ds["optimal_feasible_fraction"])
        if float(opt) == 0.0:
            head = f"* **{name}: J = 0** ({e0:.2f} J; every stiffness on the grid costs energy)"
        else:
            head = (f"* **{name} {float(opt):.2f} N·m/rad, {e_opt:.2f} J, {fmt_value(100 * (e_opt - e0) / e0, '+.2f')} % vs "
                    f"J = 0** (continuous optimum from the 10-step grid; {float(fo):.2f} N·m/rad, "
                    f"{fmt_value(100 * (fo.attrs['metabolic_energy'] - fe[0]) / fe[0], '+.2f')} % from the 1-step grid)")
        tail = (f"; below the J = 0 energy for {below.min():g} ≤ J ≤ {below.max():g} N·m/rad (1-step grid)"
                if below.size else "")
        out.append(f"{head}; {feas:.0f} % of the samples feasible at the optimum{tail}.")
    return out


def activity_lines(r: Run) -> list[str]:
    """Per muscle at J = 0 in 35–65 % GC: mean and max activation, mean MTU force, both modes."""
    lines = ["| J = 0, 35–65 % GC | " + " | ".join(SHORT[m] for m in (IL, RF, GM, HA)) + " |",
             "|---|---|---|---|---|"]
    for mode, ds in r.coarse.items():
        w = window(ds, 35, 65)
        a = ds["activation"].isel(stiffness=0).sel(muscle=[IL, RF, GM, HA]).values[:, w]
        f = ds["mtu_force"].isel(stiffness=0).sel(muscle=[IL, RF, GM, HA]).values[:, w]
        name = mode.replace("_", " ")
        lines.append(f"| {name}: activation mean / max | " +
                     " | ".join(f"{x.mean():.3f} / {x.max():.3f}" for x in a) + " |")
        lines.append(f"| {name}: MTU force mean [N] | " + " | ".join(f"{x.mean():.0f}" for x in f) + " |")
    return lines


def capacity_lines(r: Run) -> list[str]:
    out = []
    for mode, ds in r.coarse.items():
        a = ds["activation"].sel(stiffness=J_MAX)
        sf = np.abs(ds["shortfall"].sel(stiffness=J_MAX).values[window(ds, 35, 65)]).mean()
        out.append(f"* {mode.replace('_', ' ')} at J = 1000: max activation {float(a.max()):.2f} "
                   f"({SHORT[str(a.max('cycle').idxmax('muscle').values)]}), feasible on "
                   f"{100 * ds['feasible'].sel(stiffness=J_MAX).values.mean():.0f} % of the samples "
                   f"(all J: {100 * ds['feasible'].values.mean():.0f} %), mean |shortfall| in 35–65 % {sf:.1f} N·m")
    return out


def cell(text: str) -> str:
    """A markdown table cell: ``|`` escaped."""
    return text.replace("|", "\\|")


def claim_rows(r: Run) -> list[str]:
    why = WHY_PAPER if r.anatomy == "paper" else None
    head = "| # | Paper (Luo et al. 2022), short | seed | static opt. |" + (" Why |" if why is not None else "")
    lines = [head, "|---|---|---|---|" + ("---|" if why is not None else "")]
    for c in CLAIMS:
        v = [evaluate_claim(c, r.coarse[m], r.fine[m]) for m in MODES]
        row = f"| {c.id} | {cell(c.section + ': ' + c.statement)} | {cell(v[0].text)} | {cell(v[1].text)} |"
        if why is not None:
            for_verdicts, text = why.get(c.id, (("", ""), "—"))
            now = (v[0].verdict, v[1].verdict)
            if text != "—" and for_verdicts != now:
                text = f"(written for {for_verdicts[0]} / {for_verdicts[1]}, now {now[0]} / {now[1]}: re-check) {text}"
            row += f" {cell(text)} |"
        lines.append(row)
    return lines


def legend() -> str:
    """The quantity of each row (from :data:`CLAIMS`), for the text under the table."""
    items = []
    for c in CLAIMS:
        labels = list(dict.fromkeys(QUANTITIES[p.quantity].label for p in c.parts))
        items.append(f"{c.id} {' and '.join(labels)}")
    return "Quantities (window means, flexion +, extension shown as +): " + "; ".join(items) + "."


def verdict_summary(r: Run) -> dict[int, tuple[str, str]]:
    return {c.id: tuple(evaluate_claim(c, r.coarse[m], r.fine[m]).verdict for m in MODES) for c in CLAIMS}


def detail_lines(r: Run) -> list[str]:
    out = []
    for name, q in QUANTITIES.items():
        for mode, ds in r.coarse.items():
            v = q.compute(ds)
            out.append(f"{name:22s} {mode:20s} " + "  ".join(f"J={j}: {fmt_value(at(ds, v, j), q.fmt)}"
                                                           for j in DETAIL_J))
    return out


def markdown(r: Run, detail: bool = False) -> str:
    seed = r.coarse["seed"]
    lines = [f"Run {stamp()}, anatomy {r.anatomy!r}: `python scripts/paper_claims.py"
             f"{' --anatomy paper' if r.anatomy == 'paper' else ''}`.",
             f"calibration.metrics.metabolic_energy = {r.calibration.metrics.metabolic_energy:.2f} J; J = 0 rate "
             + ", ".join(f"{m.replace('_', ' ')} {float(r.coarse[m]['metabolic_rate'].values[0]):.2f} W/kg"
                         for m in MODES)
             + f" (model mass {seed.attrs['model_mass']:g} kg, stride {seed.attrs['stride_time']:.3f} s)",
             "", "Total metabolic energy of the four muscles [J per cycle]:", "", *energy_table(r), "",
             *optimum_lines(r), "", *activity_lines(r), "", *capacity_lines(r), "", *claim_rows(r), "", legend()]
    if detail:
        lines += ["", *detail_lines(r)]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    anatomy = argv[argv.index("--anatomy") + 1] if "--anatomy" in argv else "subject"
    print(markdown(run(anatomy), detail="--detail" in argv))


if __name__ == "__main__":
    main()
