"""The paper's 22 trend statements (Luo et al. 2022, §3.2–3.6) as data, evaluated on a sweep.

Prints, in markdown ready to paste into docs/sweep.md, the results of the default calibration
(``calibrate(load_gait())``, seed 0, compliant tendon) or of the paper's model
(``--anatomy paper``): the energy table, the optimum lines, the muscles' J = 0 activity, and
the trend table ``| # | paper | seed | static opt. |`` (plus "Why" for the paper's model) with a
verdict computed by the rules below. A calibration change needs only a re-run and a paste.

Run: ``python scripts/paper_claims.py [--anatomy paper] [--detail] [--compare OLD.md]`` (≈ 7 s
of CPU per anatomy: one calibration, ≈ 5 s, then sweeps on 0:10:1000 and 0:1:1000 N·m/rad in
both redistribution modes). ``--detail`` also prints every quantity at J = 0, 100, 200, 600,
1000; ``--compare OLD.md`` (the saved output of an earlier run, e.g. before a calibration change)
lists the rows whose verdicts changed since.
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
In ``scripts/verdict_rules.py`` (its docstring states them; tests/unit/test_paper_claims.py
checks them): monotone within a relative tolerance, turning points on the 1-step grid, ≈ 0,
levels off, accelerates; a statement of several parts is ``yes`` if every part is, ``no`` if
none is, else ``partly``.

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

sys.path.insert(0, str(Path(__file__).resolve().parent))
from verdict_rules import (  # noqa: E402  (the script directory, also when imported by path)
    PATTERNS,
    Verdict,
    accelerates_verdict,
    changed_lines,
    combine,
    fmt_value,
    levels_off_verdict,
    monotone_verdict,
    read_verdicts,
    turning_verdict,
    unchanged_verdict,
    zero_at_start_verdict,
    zero_verdict,
)

IL, RF, GM, HA = "iliopsoas", "rectus_femoris", "gluteus_maximus", "hamstrings"
SHORT = {IL: "IL", RF: "RF", GM: "GM", HA: "HA"}
TABLE_J = (0, 50, 100, 200, 300, 500, 700, 1000)
DETAIL_J = (0, 100, 200, 600, 1000)
COARSE_STEP, FINE_STEP, J_MAX = 10.0, 1.0, 1000.0
MODES = ("seed", "static_optimization")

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
    Claim(1, "§3.2", "assistance moment in 35–65 % grows with J (the paper's \"downward trend\" in its "
          "extension-positive sign)",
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
    10: (("partly", "yes"), "seed: the hamstrings' moment rises to ≈ 400 N·m/rad, then jags (drops of up to 19 % "
         "from one grid stiffness to the next): the seed iteration's conservative a = 1 force depends on its "
         "path (\"Mode seed\"); at 1000 N·m/rad the hamstrings' activation is at most 0.80 at the samples with a "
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
    if part.pattern not in PATTERNS:
        raise ValueError(f"unknown pattern {part.pattern!r}")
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
    raise AssertionError(p)  # every pattern of PATTERNS is handled above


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
    """Statement id -> (seed verdict, static-optimization verdict)."""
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
    """``[--anatomy paper] [--detail] [--compare EARLIER_OUTPUT.md]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    anatomy = argv[argv.index("--anatomy") + 1] if "--anatomy" in argv else "subject"
    r = run(anatomy)
    print(markdown(r, detail="--detail" in argv))
    if "--compare" in argv:
        earlier = Path(argv[argv.index("--compare") + 1])
        print(f"\nVerdicts changed since {earlier.name}:\n")
        print("\n".join(changed_lines(read_verdicts(earlier.read_text()), verdict_summary(r))))


if __name__ == "__main__":
    main()
