"""The compiled fiber-state passes of the sweep (exotendon._fiber_jit) are their NumPy references
bit for bit: the inverse dynamics (exotendon.muscle.inverse_dynamics), the static optimization's
linearization (muscle.CompliantLinearization.coefficients) and the seed rule's force range (the
relation F = cos α F_max (f_L f_V a + f_PE) at the inverse dynamics' fiber state, written out below
in NumPy), for both tendons, both pennation models and both curve sets, on the calibration stored
in tests/data. The seed pass re-evaluates only cells whose force moved: checked against a fresh
evaluation after a change of a few cells."""

from __future__ import annotations

import numpy as np
import pytest

from exotendon import muscle
from exotendon._fiber_jit import FiberPass, SampleLinearization
from exotendon._sweep_kernel import sweep_model
from exotendon.curves import TENDON_STRAIN_AT_ONE_NORM_FORCE, get_curve_set
from exotendon.numerics import periodic_derivative
from tests.stored_calibration import stored_sweep_calibration

FIELDS = ("activation", "tendon_length", "fiber_length", "fiber_velocity", "fiber_power", "mtu_power",
          "metabolic_power")
VARIANTS = [("compliant", "none", "luo2022"), ("rigid", "none", "luo2022"),
            ("compliant", "constant_thickness", "luo2022"), ("compliant", "none", "degroote2016")]


@pytest.fixture(scope="module")
def model():
    return sweep_model(stored_sweep_calibration())


def forces(model, k=6, seed=0):
    """(k, M, N) forces around the calibration's: scaled by 0.5–1.5, one row with slack tendons."""
    rng = np.random.default_rng(seed)
    f = model.base_force[None] * rng.uniform(0.5, 1.5, (k,) + model.base_force.shape)
    f[-1, :, ::7] = -5.0  # a tendon cannot push: F ≤ 0 is the slack length
    f[-1, :, 3::7] = 0.0
    return np.ascontiguousarray(f)


def fibers(model, tendon, pennation, curves):
    return FiberPass(model.lmt, model.vmt, model.arrays, get_curve_set(curves), tendon=tendon, pennation=pennation,
                     stride_time=model.stride_time)


def reference_range(model, force, tendon="compliant", pennation="none", curves="luo2022"):
    """F(a = 0), F(a = 1) and the activation of ``force`` (K, M, N) at its own fiber state, NumPy."""
    c, p = get_curve_set(curves), model.arrays
    fmax, l0, ls = (np.asarray(a, dtype=float)[:, None] for a in (p.max_isometric_force, p.optimal_fiber_length,
                                                                 p.tendon_slack_length))
    h = np.asarray(p.fiber_thickness if pennation == "constant_thickness" else np.zeros(fmax.size))[:, None]
    scale = TENDON_STRAIN_AT_ONE_NORM_FORCE / np.asarray(p.tendon_strain_at_one_norm_force, dtype=float)[:, None]
    if tendon == "rigid":
        lt = ls
    else:
        lt = ls * (1.0 + c.tendon_force_length_inverse(np.maximum(force / fmax, 0.0)) / scale)
    x = np.maximum(model.lmt - lt, muscle.MIN_FIBER_PROJECTION * l0)
    lm = np.hypot(x, h)
    cos_a = x / lm
    vm = cos_a * model.vmt if tendon == "rigid" else periodic_derivative(lm, model.stride_time)
    vmax = np.asarray(p.max_fiber_velocity, dtype=float)[:, None]
    denom = c.active_force_length(lm / l0) * c.force_velocity(-vm / vmax)
    denom = np.where(np.abs(denom) < muscle.ACTIVE_MULTIPLIER_FLOOR, muscle.ACTIVE_MULTIPLIER_FLOOR, denom)
    passive = cos_a * fmax * c.passive_force_length(lm / l0)
    active = cos_a * fmax * denom
    return passive, passive + active, (force - passive) / active


@pytest.mark.parametrize("tendon, pennation, curves", VARIANTS)
def test_state_is_the_inverse_dynamics_bit_for_bit(model, tendon, pennation, curves):
    f = forces(model)
    with np.errstate(all="ignore"):
        got = fibers(model, tendon, pennation, curves).state(f)
        ref = muscle.inverse_dynamics(model.lmt, f, model.arrays, stride_time=model.stride_time, curves=curves,
                                      tendon=tendon, pennation=pennation, mtu_velocity=model.vmt)
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name), err_msg=name)
    assert np.any(ref.activation < 0)  # the negative activations of the slack row are exercised


@pytest.mark.parametrize("tendon, pennation, curves", VARIANTS)
def test_passive_force_is_the_reference(model, tendon, pennation, curves):
    """FiberPass.passive (the seed rule's a = 0 force, pointwise) is the reference's a = 0 force
    bit for bit. (The seed iteration's a = 1 force and its re-evaluation of moved cells are
    tests/unit/test_seed_kernel.py's.)"""
    fp = fibers(model, tendon, pennation, curves)
    f = forces(model, k=5, seed=1)
    with np.errstate(all="ignore"):
        low, _, _ = np.broadcast_arrays(*reference_range(model, f, tendon, pennation, curves))
        for k in range(f.shape[0]):
            np.testing.assert_array_equal(fp.passive(f[k]), low[k])


@pytest.mark.parametrize("pennation", ["none", "constant_thickness"])
def test_sample_linearization_is_compliant_linearization_bit_for_bit(model, pennation):
    q = muscle.CompliantLinearization.at(model.lmt, model.vmt, model.arrays, curves=model.curves,
                                         pennation=pennation)
    f = forces(model, k=4, seed=2)
    force = np.ascontiguousarray(np.moveaxis(f, -1, -2).reshape(-1, f.shape[1]))  # (K·N, M) rows
    sample = np.tile(np.arange(f.shape[2]), f.shape[0])
    lin = SampleLinearization(q, sample.size)
    rows = np.flatnonzero(np.arange(sample.size) % 3 != 1)
    with np.errstate(all="ignore"):
        active, passive = lin.coefficients(force, rows, sample)
        ref_a, ref_p = q.coefficients(force[rows], sample[rows])
    np.testing.assert_array_equal(active, ref_a)
    np.testing.assert_array_equal(passive, ref_p)
    out = (np.empty((2, force.shape[1])), np.empty((2, force.shape[1])))
    a2, _ = lin.coefficients(force[[5, 9]], np.arange(2), sample[[5, 9]], out=out)
    assert a2 is out[0]
    np.testing.assert_array_equal(a2, q.coefficients(force[[5, 9]], sample[[5, 9]])[0])
