"""The verdict rules (scripts/verdict_rules.py) of scripts/paper_claims.py (the paper's 22 trend
statements as data).

The scripts are not package modules, so paper_claims is imported by path (as
tests/validation/test_anatomy_opensim.py imports scripts/make_muscle_paths.py); it puts its own
directory on ``sys.path`` and imports verdict_rules from there. The rules are checked on
synthetic curves whose answer is known by construction, then the statements are evaluated end
to end on the fixed calibration of tests/data (test_sweep_reference.py), where two answers follow
from the spring law alone.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("paper_claims", REPO / "scripts" / "paper_claims.py")
pc = importlib.util.module_from_spec(_spec)
sys.modules["paper_claims"] = pc  # its dataclasses look their module up there
_spec.loader.exec_module(pc)
vr = sys.modules["verdict_rules"]  # the copy paper_claims imported

J = np.arange(0.0, 1001.0, 10.0)
J1 = np.arange(0.0, 1001.0, 1.0)


# ---------------------------------------------------------------------------- monotone


def test_an_increasing_curve_increases_and_does_not_decrease():
    v = 3.0 + 0.02 * J + 0.5 * np.sqrt(J)  # strictly increasing
    assert vr.monotone_verdict(J, v, +1).verdict == "yes"
    assert vr.monotone_verdict(J, v, -1).verdict == "no"
    assert vr.monotone_verdict(J, -v, -1).verdict == "yes"
    assert vr.shape(v).name == "rises"


def test_wiggles_below_the_reversal_tolerance_keep_a_curve_monotone():
    v = J / 1000.0  # range 1
    wiggly = v + 0.2 * vr.REVERSAL_TOL * np.sin(J / 7.0)  # reversals ≤ 0.4 × tolerance × range
    assert vr.monotone_verdict(J, wiggly, +1).verdict == "yes"
    # one dip of twice the tolerance is a reversal: increases only partly
    dipped = v.copy()
    dipped[50:60] -= 2 * vr.REVERSAL_TOL
    assert vr.shape(dipped).name == "rises then falls then rises"
    assert vr.monotone_verdict(J, dipped, +1).verdict == "partly"


def test_rise_then_fall_is_partly_for_increases_and_for_decreases_only_if_it_ends_lower():
    up_down_lower = np.where(J <= 200, J, 400 - 1.5 * J)  # 0 → 200 at 200 → −1100
    assert vr.monotone_verdict(J, up_down_lower, +1).verdict == "partly"  # first move up
    assert vr.monotone_verdict(J, up_down_lower, -1).verdict == "partly"  # net change down
    up_down_higher = np.where(J <= 500, J, 1000 - J) + 0.1 * J  # ends above its start, first move up
    assert vr.monotone_verdict(J, up_down_higher, -1).verdict == "no"
    sh = vr.shape(up_down_lower)
    assert sh.name == "rises then falls" and J[sh.pivots[1]] == 200.0


def test_a_flat_curve_is_unchanged_neither_increasing_nor_decreasing():
    v = 10.0 + 0.01 * np.sin(J / 50.0) + 0.3 * J / 1000  # range ≈ 3 % of the magnitude
    assert vr.shape(v).name == "unchanged"
    assert vr.unchanged_verdict(J, v).verdict == "yes"
    assert vr.monotone_verdict(J, v, +1).verdict == "no"
    assert vr.unchanged_verdict(J, 10.0 + 1.5 * J / 1000).verdict == "partly"  # 13 % of max
    assert vr.unchanged_verdict(J, 10.0 + 5.0 * J / 1000).verdict == "no"  # 33 % of max


def test_zigzag_pivots():
    assert vr.zigzag(np.array([0.0, 2.0, 1.0, 3.0]), 0.5) == [0, 1, 2, 3]
    assert vr.zigzag(np.array([0.0, 2.0, 1.8, 3.0]), 0.5) == [0, 3]
    assert vr.zigzag(np.array([0.0, -0.3, 0.2, -2.0, 5.0]), 0.5) == [0, 3, 4]


# ---------------------------------------------------------------------------- turning points


def test_a_turning_point_is_found_at_the_right_stiffness():
    v = 50.0 + 1e-3 * (J1 - 137.0) ** 2
    r = vr.turning_verdict(J1, v, "min", near=200.0)
    assert r.verdict == "yes" and r.turning == 137.0  # 137 is within a factor 2 of 200
    r = vr.turning_verdict(J1, v, "min", near=400.0)
    assert r.verdict == "partly" and r.turning == 137.0  # the shape, but not near 400
    assert vr.turning_verdict(J1, v, "max", near=200.0).verdict == "no"  # no interior maximum
    assert vr.turning_verdict(J1, -v, "max", near=200.0).turning == 137.0


def test_a_small_energy_dip_counts_and_a_dip_below_the_turn_tolerance_does_not():
    # 2 % saving at J = 13, then a large rise (an energy curve of the default model's kind)
    v = 100.0 - 2.0 * np.minimum(J1, 13.0) / 13.0 + 0.2 * np.maximum(J1 - 13.0, 0.0)
    r = vr.turning_verdict(J1, v, "min", near=200.0)
    assert r.verdict == "partly" and r.turning == 13.0
    tiny = 100.0 - 0.5 * vr.TURN_TOL * 100.0 * np.minimum(J1, 5.0) / 5.0 + 0.2 * np.maximum(J1 - 5.0, 0.0)
    assert vr.turning_verdict(J1, tiny, "min", near=200.0).verdict == "no"
    assert vr.turning_verdict(J1, J1 + 1.0, "min", near=200.0).verdict == "no"  # monotone: no turning point


# ---------------------------------------------------------------------------- the other parts


def test_zero_levels_off_accelerates_and_combine():
    decay = 10.0 * np.exp(-J / 100.0)  # ≈ 0 above 600 (2.5e-2), levels off above 350
    assert vr.zero_verdict(J, decay, 600.0).verdict == "yes"
    assert vr.zero_verdict(J, decay + 2.0, 600.0).verdict == "no"  # a floor of 17 % of max
    assert vr.zero_at_start_verdict(J, J / 100.0).verdict == "yes"
    assert vr.zero_at_start_verdict(J, decay).verdict == "no"
    assert vr.levels_off_verdict(J, decay, 350.0).verdict == "yes"
    assert vr.levels_off_verdict(J, J, 350.0).verdict == "no"
    assert vr.accelerates_verdict(J, J**2, 200.0, +1).verdict == "yes"
    assert vr.accelerates_verdict(J, np.sqrt(J), 200.0, +1).verdict == "no"
    assert vr.combine(["yes", "yes"]) == "yes"
    assert vr.combine(["no", "no"]) == "no"
    assert vr.combine(["yes", "no"]) == "partly"
    assert vr.combine(["partly"]) == "partly"


def test_a_saved_table_is_read_back_and_the_changed_rows_are_listed():
    table = ("| # | Paper | seed | static opt. |\n|---|---|---|---|\n"
             "| 4 | §3.2: x | yes: rises (0 → 1) | partly: rises [yes]; y [no] |\n"
             "| 5 | §3.3: z | no: falls (1 → 0) | no: falls (1 → 0) |\n")
    before = vr.read_verdicts(table)
    assert before == {4: ("yes", "partly"), 5: ("no", "no")}
    assert vr.changed_lines(before, {4: ("yes", "yes"), 5: ("no", "no")}) == ["* **4**: SO partly → yes"]
    assert vr.changed_lines(before, before) == ["* no verdict changed"]


# ---------------------------------------------------------------------------- the data


def test_the_22_statements_are_well_formed():
    assert [c.id for c in pc.CLAIMS] == list(range(1, 23))
    for c in pc.CLAIMS:
        assert c.parts and c.section.startswith("§")
        for p in c.parts:
            assert p.quantity in pc.QUANTITIES
            assert p.pattern in pc.PATTERNS
            needs_j = p.pattern not in ("increases", "decreases", "unchanged", "zero_at_start")
            assert (p.at is not None) == needs_j, (c.id, p)
    assert set(pc.WHY_PAPER) <= {c.id for c in pc.CLAIMS}
    for verdicts, _ in pc.WHY_PAPER.values():
        assert set(verdicts) <= set(vr.VERDICTS)


@pytest.fixture(scope="module")
def fixed_run():
    """Both grids, both modes, on the calibration stored in tests/data (it does not move)."""
    from exotendon.stiffness_sweep import sweep
    from tests.stored_calibration import stored_sweep_calibration

    cal = stored_sweep_calibration()
    coarse = {m: sweep(cal, J, redistribution=m) for m in pc.MODES}
    fine = {m: sweep(cal, J1, redistribution=m) for m in pc.MODES}
    return pc.Run("subject", cal, coarse, fine)


def test_statements_evaluate_on_a_sweep_and_obey_the_spring_law(fixed_run):
    rows = pc.claim_rows(fixed_run)
    assert len(rows) == 2 + len(pc.CLAIMS)
    for row in rows[2:]:
        cells = [c.strip() for c in row.strip("|").split(" | ")]
        assert len(cells) == 4 and all(c.split(":")[0] in vr.VERDICTS for c in cells[2:]), row
    claims = {c.id: c for c in pc.CLAIMS}
    seed = [pc.evaluate_claim(claims[i], fixed_run.coarse["seed"], fixed_run.fine["seed"]) for i in (1, 2)]
    so = [pc.evaluate_claim(claims[i], fixed_run.coarse["static_optimization"],
                            fixed_run.fine["static_optimization"]) for i in (1, 2)]
    # 1: M_J = J·max(−δ, 0) is linear in J, so its window mean rises in both modes
    assert seed[0].verdict == so[0].verdict == "yes"
    # 2: biological = target − M_J does not depend on the mode; its turning point is the J that
    # minimizes the window mean of |target − J·max(−δ, 0)|, computed here without the sweep
    ds = fixed_run.coarse["seed"]
    w = pc.window(ds, 35, 65)
    target = ds["target_hip_moment"].values[w]
    lever = np.maximum(-ds["hip_angle"].values[w], 0.0)
    expected = J1[int(np.argmin(np.abs(target[None, :] - J1[:, None] * lever[None, :]).mean(axis=1)))]
    assert seed[1].turning == so[1].turning == expected
    assert 0.0 < expected < 1000.0
