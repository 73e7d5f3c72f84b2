"""The default (anatomical) model on the default cycle, static optimization at J = 0 (issue 10).

* The active flexors carry at least half of the mean flexion moment in 35–65 % of the cycle
  (on main before issue 10 they carried about 1 of 19.7 N·m: the flexors were passive).
* No fiber is stretched beyond 1.2 l0 while walking.
* The paper variant (``anatomy="paper"``) still shows the old double counting, for contrast
  (recorded, with the decomposition).

Run with ``-s`` to see the numbers.
"""

from __future__ import annotations

import pytest

from exotendon import calibration as C
from exotendon.moment_decomposition import decompose

#: Largest fiber stretch while walking (issue 10; Arnold & Delp 2011 operating lengths).
MAX_STRETCH = C.MAX_WALKING_FIBER_STRETCH


@pytest.fixture(scope="module")
def default_decomposition(default_calibration):
    # default_calibration (root conftest.py) is C.calibrate(load_gait()), seed 0
    return decompose(default_calibration, stiffness=0.0, redistribution="static_optimization")


def _show(label, d):
    w = d["window_mean"]
    print(f"\n{label}: 35–65 % means [N·m]: measured {w['measured']:.2f}, passive {w['passive']:.2f} "
          f"(muscles {w['passive_muscle']:.2f}, joint {w['passive_joint']:.2f}), active flexors "
          f"{w['active_flexor']:.2f}, active extensors {w['active_extensor']:.2f}; peak forces "
          + ", ".join(f"{k} {v:.0f} N at {d['peak_phase'][k]:.0f} %" for k, v in d["peak_force"].items())
          + "; max stretch " + ", ".join(f"{k} {v:.2f}" for k, v in d["max_fiber_stretch"].items()))


def test_active_flexors_carry_at_least_half_of_the_late_stance_flexion_moment(default_decomposition):
    d = default_decomposition
    _show("default (subject anatomy)", d)
    w = d["window_mean"]
    assert w["measured"] > 0.0
    assert w["active_flexor"] >= 0.5 * w["measured"]
    assert w["passive_joint"] == 0.0  # no joint passive moment on top of the Hill PEE


def test_no_fiber_stretched_beyond_1_2_l0_while_walking(default_decomposition):
    stretch = default_decomposition["max_fiber_stretch"]
    assert max(stretch.values()) <= MAX_STRETCH, stretch


def test_paper_anatomy_decomposition_is_recorded(paper_anatomy_calibration):
    # paper_anatomy_calibration (root conftest.py): C.calibrate(load_gait(), model=C.ModelSettings(anatomy="paper")), seed 0
    d = decompose(paper_anatomy_calibration)
    _show("paper anatomy (improved variant)", d)
    assert d["window_mean"]["passive_joint"] > 0.0  # Riener & Edrich 1999
