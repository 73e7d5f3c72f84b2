"""The in-place curve evaluators of the compiled sweep passes (exotendon._curve_blocks) return the
same bits as the reference curves of exotendon.curves, on dense grids with their edges (the
passive step at l̃ = 1, the force-velocity branch point ṽ = 0, the slack tendon f_T ≤ 0, signed
zeros, NaN), so the compiled passes cannot drift from the documented curves."""

from __future__ import annotations

import numpy as np
import pytest

from exotendon._curve_blocks import CurveBlocks, Luo2022Blocks, curve_blocks
from exotendon.curves import CURVE_SETS, get_curve_set, metabolic_rate


def _grid(lo: float, hi: float, *edges: float) -> np.ndarray:
    """100 001 points on [lo, hi], the edges and their float neighbours, ±0 and NaN."""
    e = np.array(edges, dtype=float)
    near = np.concatenate([e, np.nextafter(e, -np.inf), np.nextafter(e, np.inf)])
    return np.concatenate([np.linspace(lo, hi, 100_001), near, [0.0, -0.0, np.nan]])


LENGTHS = _grid(-0.5, 2.5, 1.0, 0.2, 1.8, 1e-300, -1e-300)  # l̃ < 0: NaN (f_L), 0 (f_PE)
VELOCITIES = _grid(-3.0, 3.0, 0.0, 1.0, -1.0, -0.25)
FORCES = _grid(-1.0, 5.0, 0.0, 1.0, -0.2)
CASES = [("tendon_force_length_inverse", FORCES), ("active_force_length", LENGTHS),
         ("passive_force_length", LENGTHS), ("force_velocity", VELOCITIES)]


def test_the_fast_evaluators_are_used_for_luo2022_only():
    assert type(curve_blocks(get_curve_set("luo2022"))) is Luo2022Blocks
    assert type(curve_blocks(get_curve_set("degroote2016"))) is CurveBlocks


@pytest.mark.parametrize("name", CURVE_SETS)
@pytest.mark.parametrize("curve, x", CASES, ids=[c[0] for c in CASES])
def test_block_curve_is_the_reference_bit_for_bit(name, curve, x):
    reference = getattr(get_curve_set(name), curve)
    blocks = curve_blocks(get_curve_set(name))
    x_in = x.copy()
    out = np.full_like(x, 12345.0)
    with np.errstate(all="ignore"):
        got = getattr(blocks, curve)(x_in, out)
        expected = reference(x)
    assert got is out
    np.testing.assert_array_equal(x_in, x)  # the input is left alone
    np.testing.assert_array_equal(got, expected)  # NaN where the reference has NaN
    real = ~np.isnan(expected)
    np.testing.assert_array_equal(np.signbit(got[real]), np.signbit(expected[real]))  # signed zeros too


@pytest.mark.parametrize("name", CURVE_SETS)
def test_block_metabolic_rate_is_the_reference_bit_for_bit(name):
    out = np.empty_like(VELOCITIES)
    got = curve_blocks(get_curve_set(name)).metabolic_rate(VELOCITIES.copy(), out)
    np.testing.assert_array_equal(got, metabolic_rate(VELOCITIES))


def test_blocks_of_any_length_and_offset_give_the_same_bits():
    """NumPy's vectorized loops handle the tail of a block with masks: the value of a cell does
    not depend on the block it is evaluated in (the sweep's blocks are views of shared buffers)."""
    blocks = curve_blocks(get_curve_set("luo2022"))
    x = np.random.default_rng(13).uniform(0.3, 1.7, 4099)
    whole = blocks.active_force_length(x, np.empty_like(x))
    buffer = np.empty(5000)
    for start, stop in ((0, 1), (1, 8), (3, 4099), (17, 1043)):
        part = blocks.active_force_length(x[start:stop], buffer[:stop - start])
        np.testing.assert_array_equal(part, whole[start:stop])
