"""The pure helpers of scripts/anatomy_doc_numbers.py (the computed numbers of docs/anatomy.md).

The script is not a package module, so it is imported by path (as tests/unit/test_paper_claims.py
imports scripts/paper_claims.py); it puts its own directory on ``sys.path`` for paper_claims.
The helpers are checked on inputs whose answer is known by construction.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("anatomy_doc_numbers", REPO / "scripts" / "anatomy_doc_numbers.py")
adn = importlib.util.module_from_spec(_spec)
sys.modules["anatomy_doc_numbers"] = adn
_spec.loader.exec_module(adn)


def test_loaded_minimum_ignores_the_samples_of_a_slack_mtu():
    # muscle 0: the smallest stretch (0.2) is at a sample without force, so it must not count;
    # muscle 1: loaded everywhere; muscle 2: never loaded -> NaN
    stretch = np.array([[0.9, 0.2, 0.7, 1.1], [0.5, 0.6, 0.7, 0.8], [0.3, 0.4, 0.5, 0.6]])
    max_force = np.array([1000.0, 500.0, 100.0])
    force = np.array([[50.0, 0.0, 20.0, 300.0], [10.0, 10.0, 10.0, 10.0], [0.0, 0.5, 0.9, 0.0]])
    got = adn.loaded_minimum(stretch, force, max_force)
    # threshold LOADED·F_max = 10 N, 5 N, 1 N: muscle 0 loaded at samples 0, 2, 3
    assert got[0] == pytest.approx(0.7)
    assert got[1] == pytest.approx(0.5)
    assert np.isnan(got[2])


def test_loaded_minimum_threshold_is_a_fraction_of_max_force():
    stretch = np.array([[0.4, 0.8]])
    at_threshold = adn.LOADED * 1000.0
    assert adn.loaded_minimum(stretch, np.array([[at_threshold, 500.0]]), np.array([1000.0]))[0] == pytest.approx(0.4)
    assert adn.loaded_minimum(stretch, np.array([[0.99 * at_threshold, 500.0]]), np.array([1000.0]))[0] == pytest.approx(0.8)


def test_window_mask_is_inclusive():
    cycle = np.arange(0.0, 100.0, 1.0)
    mask = adn.window_mask(cycle, 0.0, 15.0)
    assert mask.sum() == 16 and mask[0] and mask[15] and not mask[16]


def test_percent_change_and_share():
    assert adn.percent_change(97.0, 100.0) == pytest.approx(-3.0)
    assert adn.share(9.79, 17.47) == pytest.approx(100 * 9.79 / 17.47)
    assert adn.share(1.0, 0.0) == 0.0


def test_spread_text_is_min_max_mean_and_sample_sd():
    v = [1.0, 2.0, 3.0, 4.0, 5.0]  # mean 3, sd (ddof 1) sqrt(2.5) = 1.58
    assert adn.spread_text(v, ".2f") == "1.00–5.00 (3.00 ± 1.58)"
    assert adn.spread_text([2.0], ".1f") == "2.0–2.0 (2.0 ± 0.0)"


def test_optimum_cell():
    assert adn.optimum_cell(0.0, 36.87, 36.87, show_e0=True) == "J = 0 (36.9 J at J = 0)"
    # a saving is printed with a typographic minus, a cost with a plus
    assert adn.optimum_cell(13.38, 74.86, 77.24) == f"13.4 N·m/rad, −{100 * (77.24 - 74.86) / 77.24:.2f} %"
    assert adn.optimum_cell(5.0, 101.0, 100.0).endswith("+1.00 %")


def test_slashed_is_in_the_docs_muscle_order():
    values = {"hamstrings": 4.0, "iliopsoas": 1.0, "gluteus_maximus": 3.0, "rectus_femoris": 2.0}
    assert adn.slashed(values, ".1f") == "1.0 / 2.0 / 3.0 / 4.0"
