"""exotendon's Umberger 2010 and Bhargava 2004 models against OpenSim 4.6's metabolics probes (issue 14).

The states are exotendon's: the built-in cycle's subject anatomy exported with
``exotendon.opensim.spec_from_parts``, the EMG test activations driven through
``muscle.forward_force`` (compliant tendon, periodic fibre velocity, the ``degroote2016`` curves,
which are OpenSim's), and an excitation that leads the activation by three samples (so
Umberger's A = u vs (u + a)/2 branch is exercised). OpenSim's muscles are put in exactly those
states (``exotendon.opensim.metabolics``) and every term is read from one-term probes.

Needs the optional ``opensim`` package (CI has it): the module is skipped without it.
"""

from __future__ import annotations

import numpy as np
import pytest

osim = pytest.importorskip("opensim")

from exotendon import muscle  # noqa: E402
from exotendon import opensim as oi  # noqa: E402
from exotendon.activation import periodic_shift, test_activations  # noqa: E402
from exotendon.anatomical_model import anatomical_model  # noqa: E402
from exotendon.gait import load_gait  # noqa: E402
from exotendon.numerics import periodic_derivative  # noqa: E402
from exotendon.opensim.metabolics import compare_metabolic_probes, metabolic_states  # noqa: E402

#: Acceptance bound of the brief: per muscle and sample, within 2 % of the muscle's peak power.
BRIEF_TOLERANCE_PERCENT = 2.0
#: Both sides evaluate the same formulas on the same doubles; measured ~1e-13 %. A state that
#: differs (fibre velocity, control) or a different formula shows up far above this.
ROUND_OFF_PERCENT = 1e-8
#: OpenSim's fibre length / velocity after setting the tendon state vs ours [m], [m/s].
STATE_TOLERANCE = 1e-10


@pytest.fixture(scope="module")
def comparison():
    osim.Logger.removeFileSink()
    g = load_gait()
    muscles, geometry, mass = anatomical_model(g)
    spec = oi.spec_from_parts(muscles, geometry, body_mass=mass)
    lmt = spec.mtu_length(g.hip_angle, g.knee_angle)
    state = muscle.forward_force(lmt, periodic_derivative(lmt, g.stride_time), np.asarray(test_activations(g).values),
                                 muscles, stride_time=g.stride_time, curves="degroote2016", tendon="compliant")
    assert state.converged
    excitation = periodic_shift(np.asarray(state.activation), -3.0)
    states = metabolic_states(g.hip_angle, g.knee_angle, state, stride_time=g.stride_time,
                              excitation=excitation, muscles=muscles)
    return spec, states, compare_metabolic_probes(spec, states, muscles)


def test_opensim_is_put_in_our_muscle_states(comparison):
    spec, states, _ = comparison
    for name in ("umberger2010", "bhargava2004"):
        ds = oi.metabolics.opensim_metabolic_power(spec, states, name)
        assert float(np.abs(ds["fiber_length_error"]).max()) < STATE_TOLERANCE
        assert float(np.abs(ds["fiber_velocity_error"]).max()) < STATE_TOLERANCE


def test_muscle_mass_formula_is_opensims(comparison):
    """OpenSim's own mass F_max/σ ρ l0 (0.25 MPa, 1059.7 kg/m³) equals ours with those constants."""
    _, _, c = comparison
    assert float(np.abs(c["mass_difference"]).max()) < 1e-12


@pytest.mark.parametrize("model", ["umberger2010", "bhargava2004"])
def test_every_term_matches_the_probe(comparison, model):
    _, _, c = comparison
    diff = c["max_difference_percent"].sel(metabolic_model=model).dropna("term", how="all")
    terms = set(diff["term"].values.tolist())
    expected = ({"activation_maintenance", "shortening_lengthening"} if model == "umberger2010"
                else {"activation", "maintenance", "shortening"}) | {"mechanical_work", "minimum_heat", "total"}
    assert terms == expected
    assert float(diff.max()) < ROUND_OFF_PERCENT < BRIEF_TOLERANCE_PERCENT, diff.to_pandas()


@pytest.mark.parametrize("model", ["umberger2010", "bhargava2004"])
def test_the_cycle_exercises_every_branch(comparison, model):
    """The comparison is not vacuous: shortening and lengthening, negative work, u > a and u < a,
    and both safeguards."""
    _, states, c = comparison
    ours = c["exotendon_power"].sel(metabolic_model=model)
    v = states["fiber_velocity"].values
    assert (v > 0).any() and (v < 0).any()
    assert float(ours.sel(term="mechanical_work").min()) < 0.0
    u, a = states["excitation"].values, states["activation"].values
    assert (u > a + 0.01).any() and (u < a - 0.01).any()
    assert float(np.abs(ours.sel(term="total")).max()) > 10.0   # W: real power, not zeros
    # both safeguards act somewhere: the 1 W/kg heat floor, and the no-negative-total clamp
    # (total exactly 0 where the negative work exceeds the heat)
    assert float(ours.sel(term="minimum_heat").max()) > 0.0
    clamped = (np.abs(ours.sel(term="total")) < 1e-9) & (ours.sel(term="mechanical_work") < 0)
    assert bool(clamped.any())


def test_probes_match_at_a_sweeps_states(degroote2016_short_calibration, degroote2016_short_states):
    """The same on the states of a stiffness sweep (seed rule, J = 30 N·m/rad near J*, compliant
    tendon), from a short calibration with OpenSim's curves, u = a as in the sweep's comparison.

    The calibration and the sweep are the session's (root conftest.py, shared with
    test_opensim_forward.py): ``calibrate(load_gait(), CalibrationSettings(maxiter=20),
    model=ModelSettings(curves="degroote2016"))`` and its ``sweep(cal, [0.0, 30.0])``."""
    from exotendon.opensim.metabolics import sweep_states

    cal = degroote2016_short_calibration
    ds = degroote2016_short_states
    states = sweep_states(ds, cal, 30.0)
    spec = oi.spec_from_calibration(cal)
    c = compare_metabolic_probes(spec, states, cal.muscles)
    assert float(c["max_difference_percent"].max()) < ROUND_OFF_PERCENT < BRIEF_TOLERANCE_PERCENT
