"""Unit tests of exotendon.emg: analytic checks of the EMG-to-activation chain (docs/emg.md)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exotendon.emg import (
    EMD_MAX,
    EMD_MIN,
    EmgSettings,
    crosstalk_report,
    delay_envelopes,
    emg_activations,
    first_order_dynamics,
    normalize,
    recursive_coefficients,
    recursive_filter,
    remove_baseline,
    shape_factor_derivative,
    shape_factor_map,
)
from exotendon.errors import GaitDataError, ParameterError

N = 100
PHASE = np.arange(N) / N


def bumps(m: int = 4) -> np.ndarray:
    """m smooth periodic envelopes with a floor (arbitrary units)."""
    return np.stack([0.3 + np.exp(-((np.mod(PHASE - 0.2 * k, 1.0) - 0.5) / 0.08) ** 2) for k in range(m)])


# ----------------------------------------------------------------------------- 1-2 processing


def test_baseline_minimum_reaches_zero_and_peak_normalization_reaches_one():
    e = normalize(remove_baseline(bumps()))
    assert np.allclose(e.min(axis=1), 0.0) and np.allclose(e.max(axis=1), 1.0)


def test_baseline_percentile_is_clipped_at_zero():
    e = remove_baseline(bumps(), "percentile", 10.0)
    assert e.min() == 0.0 and (e == 0).sum(axis=1).min() >= 9


def test_reference_normalization_divides_and_clips():
    e = normalize(np.array([[0.0, 1.0, 3.0]]), "reference", [2.0])
    assert e.tolist() == [[0.0, 0.5, 1.0]]


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: remove_baseline(bumps(), "median"), "method = 'median'; expected one of"),
        (lambda: remove_baseline(bumps(), "percentile", 80.0), r"percentile = 80.0; expected within \[0, 50\]"),
        (lambda: normalize(bumps(), "reference"), "reference is missing"),
        (lambda: normalize(bumps(2), "reference", [1.0, -1.0]), "reference = .*expected positive"),
        (lambda: normalize(np.zeros((1, 10))), "expected a positive peak"),
        (lambda: remove_baseline([[1.0, np.nan, 2.0]]), "NaN or inf"),
    ],
)
def test_processing_bad_inputs(call, match):
    with pytest.raises((ParameterError, GaitDataError), match=match):
        call()


# ----------------------------------------------------------------------------- 3 delay


def test_delay_is_per_muscle_periodic_and_sub_sample():
    e = bumps(2)
    out = delay_envelopes(e, [0.0, 0.05], 1.0)  # 5 samples for muscle 1
    assert np.allclose(out[0], e[0]) and np.allclose(out[1], np.roll(e[1], 5))
    half = delay_envelopes(e, [0.005, 0.005], 1.0)  # half a sample: mean of neighbours
    assert np.allclose(half, 0.5 * (e + np.roll(e, 1, axis=1)))


def test_delay_population_shape_and_bounds_preserved():
    d = np.random.default_rng(0).uniform(EMD_MIN, EMD_MAX, (7, 4))
    x = delay_envelopes(normalize(remove_baseline(bumps())), d, 1.1)
    assert x.shape == (7, 4, N) and x.min() >= 0.0 and x.max() <= 1.0


def test_delay_out_of_bounds_names_the_parameter():
    with pytest.raises(ParameterError, match=r"^delay = 0.2 s is out of bounds; expected within \[0.01, 0.1\] s$"):
        emg_activations(bumps(), 1.0, delay=0.2)


# ----------------------------------------------------------------------------- 4-5 dynamics


def test_recursive_filter_unit_dc_gain_and_coefficient_constraint():
    alpha, b1, b2 = recursive_coefficients(0.02, 0.06, 0.01)
    assert alpha - (1 + b1 + b2) == pytest.approx(0.0, abs=1e-15)
    g = np.roots([1.0, b1, b2])  # poles of 1 + b1 z^-1 + b2 z^-2
    assert np.all(np.abs(g) < 1) and np.all(np.isreal(g)) and np.all(g.real > 0)
    u = recursive_filter(np.full((3, N), 0.37), 0.02, 0.06, 1.0)
    assert np.allclose(u, 0.37, atol=1e-12)


def test_recursive_filter_is_the_periodic_solution_of_the_recursion():
    # imported here, not at the top: scipy.signal imports scipy.stats (~0.7 CPU-s), which nothing
    # else in the suite needs, and every xdist worker imports every test module when it collects
    import scipy.signal

    e = normalize(remove_baseline(bumps()))
    u = recursive_filter(e, np.array([0.01, 0.02, 0.04, 0.08]), 0.05, 1.05)
    alpha, b1, b2 = recursive_coefficients(np.array([0.01, 0.02, 0.04, 0.08]), 0.05, 1.05 / N)
    resid = u - (alpha[:, None] * e - b1[:, None] * np.roll(u, 1, 1) - b2[:, None] * np.roll(u, 2, 1))
    assert np.abs(resid).max() < 1e-12  # the recursion holds at every sample, across the wrap too
    # and equals the steady state of running the recursion over many cycles (scipy.signal.lfilter)
    for m in range(4):
        y = scipy.signal.lfilter([alpha[m]], [1.0, b1[m], b2[m]], np.tile(e[m], 40))
        assert np.allclose(y[-N:], u[m], atol=1e-10)
    assert u.min() >= -1e-12 and u.max() <= 1 + 1e-12  # non-negative impulse response: stays in [0, 1]


def test_first_order_constant_input_and_periodicity():
    assert np.allclose(first_order_dynamics(np.full((2, N), 0.6), 0.015, 0.05, 1.0), 0.6)
    e = normalize(remove_baseline(bumps()))
    ta, td, t = np.array([0.01, 0.015, 0.03, 0.05]), np.array([0.04, 0.05, 0.08, 0.15]), 1.05
    a = first_order_dynamics(e, ta, td, t)
    c = np.exp(-(t / N) / np.where(e > a, ta[:, None], td[:, None]))
    assert np.abs(np.roll(a, -1, 1) - (c * a + (1 - c) * e)).max() < 1e-12  # periodic, exact steps


def test_first_order_step_gives_the_activation_and_deactivation_time_constants():
    n, t = 2000, 2.0  # 1 ms samples; on for the first half, off for the second
    e = (np.arange(n) < n // 2).astype(float)[None, :]
    a = first_order_dynamics(e, 0.015, 0.050, t)[0]
    dt = t / n
    assert a[15] == pytest.approx(1 - np.exp(-15 * dt / 0.015), abs=1e-6)  # 63 % after tau_act
    assert a[15] == pytest.approx(1 - np.exp(-1), abs=1e-6)
    assert a[n // 2 + 50] == pytest.approx(np.exp(-1), abs=1e-6)  # 37 % after tau_deact


def test_shape_factor_map_monotone_endpoints_and_derivative():
    u = np.linspace(0, 1, 201)
    for shape in (-3.0, -1.5, -1e-9, 0.0):
        a = shape_factor_map(u, shape)
        assert a[0] == 0.0 and a[-1] == pytest.approx(1.0) and np.all(np.diff(a) > 0)
        h = 1e-6
        fd = (shape_factor_map(u[1:-1] + h, shape) - shape_factor_map(u[1:-1] - h, shape)) / (2 * h)
        assert np.allclose(shape_factor_derivative(u[1:-1], shape), fd, rtol=1e-6)
    assert np.allclose(shape_factor_map(u, 0.0), u)
    with pytest.raises(ParameterError, match=r"shape_factor = 0.5; expected within \[-3, 0\]"):
        shape_factor_map(u, 0.5)


# ----------------------------------------------------------------------------- chain, settings


@pytest.mark.parametrize("dynamics", ["first_order", "recursive", "none"])
def test_emg_activations_population_matches_single_calls(dynamics):
    s = EmgSettings(dynamics=dynamics)
    rng = np.random.default_rng(1)
    d = rng.uniform(EMD_MIN, EMD_MAX, (5, 4))
    shape = rng.uniform(-3, 0, (5, 4))
    pop = emg_activations(bumps(), 1.05, s, delay=d, dynamics_params={"shape_factor": shape})
    assert pop.dims == ("candidate", "muscle", "cycle") and pop.shape == (5, 4, N)
    assert float(pop.min()) >= 0.0 and float(pop.max()) <= 1.0
    one = emg_activations(bumps(), 1.05, s, delay=d[3], dynamics_params={"shape_factor": shape[3]})
    assert one.dims == ("muscle", "cycle") and np.allclose(one.values, pop.values[3], atol=1e-12)


def test_emg_activations_reads_muscle_names_from_a_dataarray():
    import xarray as xr

    env = xr.DataArray(bumps(2), dims=("muscle", "cycle"), coords={"muscle": ["x", "y"]})
    a = emg_activations(env, 1.0)
    assert list(a["muscle"].values) == ["x", "y"] and a.attrs["dynamics"] == "first_order"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dynamics_params": {"tau1": 0.02}}, r"dynamics_params has 'tau1'; expected keys"),
        ({"dynamics_params": {"tau_activation": 0.5}},
         r"^tau_activation = 0.5 s is out of bounds; expected within \[0.01, 0.02\] s$"),
        ({"dynamics_params": {"shape_factor": -4.0}},
         r"^shape_factor = -4 is out of bounds; expected within \[-3, 0\]$"),
        ({"delay": np.full((3, 5), 0.05)}, r"shapes .* expected scalars, \(M,\) or \(P, M\) with M = 4"),
        ({"muscles": ["a"]}, r"muscles has 1 names for 4 envelopes"),
    ],
)
def test_emg_activations_bad_inputs(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        emg_activations(bumps(), 1.0, **kwargs)


def test_emg_activations_bad_cycle_time():
    with pytest.raises(ParameterError, match=r"^cycle_time_s = 0.0; expected a stride time > 0 s$"):
        emg_activations(bumps(), 0.0)


def test_settings_validation_messages():
    with pytest.raises(ParameterError, match=r"^EmgSettings.dynamics = 'magic': expected one of"):
        EmgSettings(dynamics="magic")
    with pytest.raises(ParameterError, match=r"^EmgSettings.delay_min = 0.08 s > delay_max = 0.05 s"):
        EmgSettings(delay_min=0.08, delay_max=0.05, delay=0.05)
    with pytest.raises(ParameterError, match=r"window 'x' = \[0, 10\] % GC; expected .* at least 20 % long"):
        EmgSettings(crosstalk_windows=(("x", 0, 10),))
    s = dataclasses.replace(EmgSettings(), crosstalk_windows=[("loading", 0, 30)])
    assert s.crosstalk_windows == (("loading", 0.0, 30.0),)


# ----------------------------------------------------------------------------- crosstalk


def test_crosstalk_flags_a_copy_of_the_neighbour_and_a_high_floor():
    vl = np.exp(-((PHASE - 0.1) / 0.05) ** 2)
    own = np.exp(-((PHASE - 0.65) / 0.05) ** 2)
    rep = crosstalk_report({
        "Rectus-femoris": own + 0.8 * vl, "Vastus-lateralis": vl,
        "gluteus_maximus": 0.5 + own, "gluteus_medius": vl, "Soleus": own,
    })
    assert rep.crosstalk == ("rectus_femoris",) and rep.baseline == ("gluteus_maximus",)
    assert rep.r("Rectus-femoris", "Vastus-lateralis", "stance") > 0.95
    assert rep.floors["gluteus_maximus"] == pytest.approx(0.5 / 1.5, abs=1e-3)
    assert "FLAG" in rep.summary()
    with pytest.raises(ParameterError, match="checked channel 'tibialis' is not among"):
        crosstalk_report({"Vastus-lateralis": vl}, checked=["tibialis"])
    with pytest.raises(GaitDataError, match="expected one cycle grid"):
        crosstalk_report({"rectus_femoris": vl, "vastus_lateralis": vl[:50]})


def test_crosstalk_record_names_each_pair_and_a_flat_window_forms_none():
    vl = np.exp(-((PHASE - 0.1) / 0.05) ** 2)
    own = np.exp(-((PHASE - 0.65) / 0.05) ** 2)
    swing_only = np.where(PHASE >= 0.6, own, 0.0)  # flat (0) through stance 0-60 %
    rep = crosstalk_report({"Rectus-femoris": own + 0.8 * vl, "Vastus-lateralis": vl, "vastus_medius": swing_only,
                            "gluteus_maximus": 0.5 + own}, checked=["Rectus-femoris", "gluteus_maximus"])
    d = rep.to_dict()
    assert d["checked"] == ["rectus_femoris", "gluteus_maximus"]
    assert d["crosstalk"] == ["rectus_femoris"] and d["baseline"] == ["gluteus_maximus"]
    # vastus medialis (the dataset's "vastus_medius") is flat in stance: r is undefined there, no pair
    assert [(p["neighbour"], p["window"]) for p in d["pairs"]] == [
        ("vastus_lateralis", "cycle"), ("vastus_lateralis", "stance"), ("vastus_medialis", "cycle")]
    assert d["neighbours"] == {"rectus_femoris": ["vastus_lateralis", "vastus_medialis"], "gluteus_maximus": []}
    stance = d["pairs"][1]
    assert stance["start_percent"] == 0.0 and stance["end_percent"] == 60.0 and stance["flagged"] is True
    assert stance["r"] == pytest.approx(np.corrcoef((own + 0.8 * vl)[:60], vl[:60])[0, 1], abs=1e-12)
    best = rep.strongest("Rectus-femoris")
    assert best.r == max(p["r"] for p in d["pairs"]) and d["max_r"] == {"rectus_femoris": best.r}
    assert rep.strongest("gluteus_maximus") is None
    import json

    assert json.loads(json.dumps(d)) == d  # JSON-ready


def test_first_order_refuses_a_grid_it_cannot_solve_and_bad_time_constants():
    with pytest.raises(ParameterError, match=r"expected cycle_time_s / tau <= 600"):
        first_order_dynamics(np.zeros((1, N)), 0.001, 0.05, 1.0)
    with pytest.raises(ParameterError, match="tau_activation, tau_deactivation must be > 0 s"):
        first_order_dynamics(np.zeros((1, N)), 0.0, 0.05, 1.0)


def test_reference_normalization_through_the_chain_and_default_crosstalk_channels():
    s = EmgSettings(normalization="reference", dynamics="none")
    a = emg_activations(bumps(2) * 10.0, 1.0, s, reference=[20.0, 20.0], muscles=["p", "q"], delay=0.01)
    assert float(a.max()) == pytest.approx(0.5, abs=1e-9)  # peak 10 above the floor 3, over 20 -> ~0.5
    vl = np.exp(-((PHASE - 0.1) / 0.05) ** 2)
    rep = crosstalk_report({"rectus_femoris": vl + 0.01 * PHASE, "vastus_lateralis": vl, "soleus": vl})
    assert list(rep.floors) == ["rectus_femoris"] and rep.flagged == ("rectus_femoris",)


def test_spectral_delay_is_exact_on_whole_samples_and_smooth_in_the_delay():
    from exotendon.emg import delay_envelopes, spectral_delay

    n, T = 100, 1.0
    t = np.arange(n) / n
    e = np.vstack([0.5 + 0.4 * np.sin(2 * np.pi * t) + 0.1 * np.cos(6 * np.pi * t)])
    for k in (0, 3, 17):
        np.testing.assert_allclose(spectral_delay(e, k * T / n, T), np.roll(e, k, axis=-1), atol=1e-12)
    # a population of delays (P, M) -> (P, M, N), equal to linear interpolation within its error
    d = np.array([[0.0123], [0.047]])
    out = spectral_delay(e, d, T)
    assert out.shape == (2, 1, n)
    np.testing.assert_allclose(out, delay_envelopes(e, d, T), atol=2e-3)
    # left and right derivatives in d at a whole sample agree (linear interpolation's do not)
    h, d0 = 1e-4, 0.03

    def slopes(f):
        left = (f(e, d0, T) - f(e, d0 - h, T)) / h
        right = (f(e, d0 + h, T) - f(e, d0, T)) / h
        return np.abs(left - right).max()

    assert slopes(spectral_delay) < 1e-2
    assert slopes(delay_envelopes) > 0.1  # a kink of 0.49 here
