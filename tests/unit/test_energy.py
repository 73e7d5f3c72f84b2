"""Unit tests of the metabolic energy models (exotendon.energy; Luo et al. 2022 eqs. 12–14)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exotendon import energy as E
from exotendon.curves import metabolic_rate, metabolic_rate_derivative
from exotendon.errors import ParameterError
from exotendon.parameters import luo2022_subject


@pytest.fixture(scope="module")
def muscles():
    return luo2022_subject().arrays()


def _inputs(muscles, activation, velocity_norm):
    """Inputs at l̃ = 1 with normalized velocity ``velocity_norm`` (M, N)."""
    l0 = muscles.optimal_fiber_length[:, None]
    vmax = muscles.max_fiber_velocity[:, None]
    v = np.asarray(velocity_norm, dtype=float)
    ones = np.ones_like(v)
    return E.MetabolicInputs.from_fiber(
        activation=activation * ones, fiber_length=l0 * ones, fiber_velocity=-v * vmax,
        active_force_length=ones, force_velocity=ones, muscles=muscles,
    )


def test_registry_and_lookup():
    model = E.get_metabolic_model("luo2022")
    assert model.name == "luo2022" and isinstance(model, E.MetabolicModel)
    assert E.get_metabolic_model() is model
    assert E.get_metabolic_model(model) is model
    # issue 14 added Umberger 2010 and Bhargava 2004 (this assertion named only luo2022 before)
    assert set(E.METABOLIC_MODELS) == {"luo2022", "umberger2010", "bhargava2004"}
    assert E.get_metabolic_model("umberger2010").name == "umberger2010"
    with pytest.raises(ParameterError, match="umberger2003"):
        E.get_metabolic_model("umberger2003")
    with pytest.raises(ParameterError, match="power"):
        E.get_metabolic_model(object())


def test_inputs_normalize_the_si_state(muscles):
    x = _inputs(muscles, 0.3, np.full((4, 2), 0.25))
    np.testing.assert_allclose(x.normalized_fiber_length, 1.0)
    np.testing.assert_allclose(x.normalized_fiber_velocity, 0.25)
    assert x.max_isometric_force.shape == (4, 1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        x.activation = 0.0  # type: ignore[misc]


def test_luo2022_known_points(muscles):
    """Isometric: f_ME(0) = 0.07, so P = a F_max V_max 0.07; shortening at ṽ = 1: 0.23 − 0.16 e^-8."""
    model = E.get_metabolic_model("luo2022")
    fmax_vmax = (muscles.max_isometric_force * muscles.max_fiber_velocity)[:, None]
    p = model.power(_inputs(muscles, 0.5, np.zeros((4, 1))))
    assert tuple(p.terms) == ("lumped",)
    np.testing.assert_allclose(p.total, 0.5 * fmax_vmax * 0.07, rtol=1e-14)
    np.testing.assert_array_equal(p.total, p.terms["lumped"])
    p = model.power(_inputs(muscles, 1.0, np.ones((4, 1))))
    np.testing.assert_allclose(p.total, fmax_vmax * (0.23 - 0.16 * np.exp(-8.0)), rtol=1e-14)
    p = model.power(_inputs(muscles, 1.0, -np.ones((4, 1))))
    np.testing.assert_allclose(p.total, fmax_vmax * (0.01 + 0.11 + 0.06 * np.exp(-23.0)), rtol=1e-14)


def test_luo2022_negative_activation_costs_nothing_and_power_is_linear_in_a(muscles):
    model = E.get_metabolic_model("luo2022")
    v = np.linspace(-0.8, 0.8, 9)[None, :] * np.ones((4, 1))
    np.testing.assert_array_equal(model.power(_inputs(muscles, -0.3, v)).total, 0.0)
    p1 = model.power(_inputs(muscles, 0.2, v)).total
    p2 = model.power(_inputs(muscles, 0.6, v)).total
    np.testing.assert_allclose(p2, 3.0 * p1, rtol=1e-14)
    assert np.all(p1 > 0.0)


def test_luo2022_velocity_derivative_matches_finite_difference(muscles):
    """dP/dṽ = a F_max V_max f_ME'(ṽ) away from the kink at ṽ = 0."""
    model = E.get_metabolic_model("luo2022")
    v = np.array([-0.6, -0.2, -0.05, 0.05, 0.3, 0.9])[None, :] * np.ones((4, 1))
    h = 1e-6
    fd = (model.power(_inputs(muscles, 0.4, v + h)).total - model.power(_inputs(muscles, 0.4, v - h)).total) / (2 * h)
    fmax_vmax = (muscles.max_isometric_force * muscles.max_fiber_velocity)[:, None]
    np.testing.assert_allclose(fd, 0.4 * fmax_vmax * metabolic_rate_derivative(v), rtol=1e-6)
    np.testing.assert_allclose(model.power(_inputs(muscles, 0.4, v)).total,
                               0.4 * fmax_vmax * metabolic_rate(v), rtol=1e-14)


def test_muscle_state_metabolic_power_comes_from_the_model(muscles):
    """inverse_dynamics' metabolic_power equals the model applied to its own fiber state."""
    from exotendon.muscle import inverse_dynamics

    t = np.arange(50) / 50
    lmt = (muscles.tendon_slack_length * 1.02 + muscles.optimal_fiber_length)[:, None] + 0.01 * np.sin(2 * np.pi * t)
    ft = 0.3 * muscles.max_isometric_force[:, None] * (1.2 + np.cos(2 * np.pi * t))
    s = inverse_dynamics(lmt, ft, muscles, stride_time=1.1)
    x = E.MetabolicInputs.from_fiber(activation=s.activation, fiber_length=s.fiber_length,
                                     fiber_velocity=s.fiber_velocity, active_force_length=s.active_force_length,
                                     force_velocity=s.force_velocity, muscles=muscles)
    np.testing.assert_allclose(E.get_metabolic_model("luo2022").power(x).total, s.metabolic_power, rtol=1e-13)


def test_a_new_metabolic_model_is_one_class(muscles, monkeypatch):
    """Adding an energy model: one class with ``power(inputs) -> MetabolicPower`` (split by term),
    passed by object to the muscle solvers, or by name once it is in ``METABOLIC_MODELS``."""
    from types import MappingProxyType

    from exotendon.muscle import inverse_dynamics

    @dataclasses.dataclass(frozen=True)
    class HeatAndWork:
        """A made-up two-term model: activation heat ∝ a F_max, work = F_max f_L f_V a ṽ V_max."""

        name = "heat_and_work"

        def power(self, x):
            a = np.clip(x.activation, 0.0, None)
            heat = 0.1 * a * x.max_isometric_force * x.max_fiber_velocity
            work = np.clip(a * x.active_force_length * x.force_velocity * x.max_isometric_force
                           * x.normalized_fiber_velocity * x.max_fiber_velocity, 0.0, None)
            return E.MetabolicPower(terms=MappingProxyType({"heat": heat, "work": work}), total=heat + work)

    t = np.arange(50) / 50
    lmt = (muscles.tendon_slack_length * 1.02 + muscles.optimal_fiber_length)[:, None] + 0.01 * np.sin(2 * np.pi * t)
    ft = 0.3 * muscles.max_isometric_force[:, None] * (1.2 + np.cos(2 * np.pi * t))
    model = HeatAndWork()
    s = inverse_dynamics(lmt, ft, muscles, stride_time=1.1, metabolic=model)
    x = E.MetabolicInputs.from_fiber(activation=s.activation, fiber_length=s.fiber_length,
                                     fiber_velocity=s.fiber_velocity, active_force_length=s.active_force_length,
                                     force_velocity=s.force_velocity, muscles=muscles)
    expected = model.power(x)
    np.testing.assert_allclose(s.metabolic_power, expected.total, rtol=1e-13)
    assert set(expected.terms) == {"heat", "work"}
    assert not np.allclose(s.metabolic_power, inverse_dynamics(lmt, ft, muscles, stride_time=1.1).metabolic_power)
    # by name: the registry entry of energy.METABOLIC_MODELS
    monkeypatch.setattr(E, "METABOLIC_MODELS", MappingProxyType({**E.METABOLIC_MODELS, "heat_and_work": model}))
    assert E.get_metabolic_model("heat_and_work") is model


# --------------------------------------------------------------------------------------------
# Umberger 2010 and Bhargava 2004 (issue 14; OpenSim 4.6's probes, docs/energy.md)
# --------------------------------------------------------------------------------------------
def _state(muscles, *, a, u=None, lt=1.0, v=0.0, f_l=1.0, f_v=1.0, f_pe=0.0):
    """Inputs (M, N) with fiber length lt l0 and fiber velocity v [l0/s, lengthening +]."""
    shape = np.broadcast_shapes(np.shape(a), np.shape(v), np.shape(lt), (4, 1))
    b = lambda x: np.broadcast_to(np.asarray(x, dtype=float), shape)  # noqa: E731
    l0 = muscles.optimal_fiber_length[:, None]
    return E.MetabolicInputs.from_fiber(
        activation=b(a), fiber_length=b(lt) * l0, fiber_velocity=b(v) * l0, active_force_length=b(f_l),
        force_velocity=b(f_v), muscles=muscles, passive_force_length=b(f_pe),
        excitation=None if u is None else b(u))


def _st(muscles):
    return np.array([E.SLOW_TWITCH_FRACTIONS[n] for n in muscles.names])[:, None]


def test_muscle_mass_is_density_times_volume(muscles):
    """m = F_max/σ ρ l0; with the model's own σ (F_max = σ PCSA) that is ρ PCSA l0."""
    x = _state(muscles, a=1.0)
    pcsa = np.array([m.pcsa for m in luo2022_subject().muscles])
    for model in (E.Umberger2010Metabolic(), E.Bhargava2004Metabolic()):
        np.testing.assert_allclose(model.muscle_mass(x)[:, 0], 1059.7 * pcsa * muscles.optimal_fiber_length, rtol=1e-12)
    opensim = E.Umberger2010Metabolic(specific_tension=0.25e6)
    np.testing.assert_allclose(opensim.muscle_mass(x) / E.Umberger2010Metabolic().muscle_mass(x), 61.0 / 25.0)


def test_slow_twitch_fractions_are_cited_values():
    assert E.SLOW_TWITCH_FRACTIONS["rectus_femoris"] == 0.3865  # Uchida et al. 2016
    assert E.SLOW_TWITCH_FRACTIONS["gluteus_maximus"] == 0.55
    # hamstrings: between its parts (0.425 ... 0.5425), F_max-weighted
    assert 0.425 < E.SLOW_TWITCH_FRACTIONS["hamstrings"] < 0.5425
    with pytest.raises(ParameterError):
        E.Umberger2010Metabolic(slow_twitch={"iliopsoas": 1.5})


def test_umberger_isometric_activation_maintenance(muscles):
    """Isometric at l0, a = u: A = a, recruited slow fraction r' (= r at u = 1), 1.5 A^0.6 (128 (1 − r') + 25)."""
    model = E.Umberger2010Metabolic()
    st = _st(muscles)
    for a in (1.0, 0.4):
        x = _state(muscles, a=a)
        p = model.power(x)
        mass = model.muscle_mass(x)
        us, uf = st * np.sin(np.pi * a / 2), (1 - st) * (1 - np.cos(np.pi * a / 2))
        r = us / (us + uf)
        np.testing.assert_allclose(p.terms["activation_maintenance"] / mass, 1.5 * a ** 0.6 * (128 * (1 - r) + 25), rtol=1e-12)
        np.testing.assert_allclose(p.terms["shortening_lengthening"], 0.0, atol=1e-12)
        np.testing.assert_allclose(p.terms["mechanical_work"], 0.0, atol=1e-12)
    # without recruitment the slow fraction is the table's
    p = E.Umberger2010Metabolic(recruitment=False).power(_state(muscles, a=0.4))
    np.testing.assert_allclose(p.terms["activation_maintenance"] / model.muscle_mass(x),
                               1.5 * 0.4 ** 0.6 * (128 * (1 - st) + 25), rtol=1e-12)


def test_umberger_excitation_above_activation_sets_a(muscles):
    """A = u when u > a, (u + a)/2 otherwise (no recruitment, isometric)."""
    model = E.Umberger2010Metabolic(recruitment=False)
    mass = model.muscle_mass(_state(muscles, a=0.3))
    h = 1.5 * (128 * (1 - _st(muscles)) + 25)
    up = model.power(_state(muscles, a=0.3, u=0.8)).terms["activation_maintenance"] / mass
    down = model.power(_state(muscles, a=0.8, u=0.3)).terms["activation_maintenance"] / mass
    np.testing.assert_allclose(up, h * 0.8 ** 0.6, rtol=1e-12)
    np.testing.assert_allclose(down, h * 0.55 ** 0.6, rtol=1e-12)


def test_umberger_shortening_and_lengthening_heat(muscles):
    """Shortening: 1.5 A² [min(−α_ST ṽ, 100) r − α_FT ṽ (1 − r)]; lengthening 1.5 A 4 α_ST ṽ (2010)."""
    model = E.Umberger2010Metabolic(recruitment=False, forbid_negative_total=False, minimum_heat=False)
    st, vmax, a = _st(muscles), 10.0, 0.6
    mass = model.muscle_mass(_state(muscles, a=a))
    a_st, a_ft = 100 / (vmax / 2.5), 153 / vmax
    for v in (-0.5, -3.0):   # -3 l0/s: the slow-twitch part hits its 100 W/kg cap
        s = model.power(_state(muscles, a=a, v=v)).terms["shortening_lengthening"] / mass
        np.testing.assert_allclose(s, 1.5 * a * a * (np.minimum(-a_st * v, 100) * st - a_ft * v * (1 - st)), rtol=1e-12)
    s = model.power(_state(muscles, a=a, v=0.7)).terms["shortening_lengthening"] / mass
    np.testing.assert_allclose(s, 1.5 * a * 4.0 * a_st * 0.7, rtol=1e-12)
    s03 = E.Umberger2010Metabolic(recruitment=False, negative_work=False, forbid_negative_total=False,
                                  minimum_heat=False).power(_state(muscles, a=a, v=0.7))
    np.testing.assert_allclose(s03.terms["shortening_lengthening"] / mass, 1.5 * a * 0.3 * a_st * 0.7, rtol=1e-12)
    np.testing.assert_allclose(s03.terms["mechanical_work"], 0.0)   # 2003: no negative work
    # above l0 the heat terms scale with f_L (AM: 0.4 + 0.6 f_L)
    lo = model.power(_state(muscles, a=a, v=-0.5, lt=1.0, f_l=0.7))
    hi = model.power(_state(muscles, a=a, v=-0.5, lt=1.2, f_l=0.7))
    np.testing.assert_allclose(hi.terms["shortening_lengthening"], 0.7 * lo.terms["shortening_lengthening"], rtol=1e-12)
    np.testing.assert_allclose(hi.terms["activation_maintenance"], (0.4 + 0.6 * 0.7) * lo.terms["activation_maintenance"], rtol=1e-12)


def test_mechanical_work_is_minus_active_force_times_velocity(muscles):
    f_max = muscles.max_isometric_force[:, None]
    l0 = muscles.optimal_fiber_length[:, None]
    for model in (E.Umberger2010Metabolic(forbid_negative_total=False, minimum_heat=False),
                  E.Bhargava2004Metabolic(forbid_negative_total=False, minimum_heat=False)):
        for v in (-0.8, 0.4):
            w = model.power(_state(muscles, a=0.5, v=v, f_l=0.9, f_v=1.2)).terms["mechanical_work"]
            np.testing.assert_allclose(w, -f_max * 0.5 * 0.9 * 1.2 * v * l0, rtol=1e-12)


def test_bhargava_terms_at_known_points(muscles):
    """Bhargava et al. 2004: activation 40/133, maintenance 74/111 W/kg recruited by sin/cos of u,
    maintenance × g(l̃), shortening −0.25 F_M V_M (total fibre force), none in lengthening."""
    model = E.Bhargava2004Metabolic(forbid_negative_total=False, minimum_heat=False)
    st = _st(muscles)
    u = 0.7
    us, uf = st * np.sin(np.pi * u / 2), (1 - st) * (1 - np.cos(np.pi * u / 2))
    for lt, g in ((1.0, 1.0), (0.75, 0.75), (1.25, 0.5), (1.6, 0.0), (0.2, 0.5)):
        x = _state(muscles, a=0.5, u=u, lt=lt)
        p = model.power(x)
        mass = model.muscle_mass(x)
        np.testing.assert_allclose(p.terms["activation"] / mass, 40 * us + 133 * uf, rtol=1e-12)
        np.testing.assert_allclose(p.terms["maintenance"] / mass, g * (74 * us + 111 * uf), rtol=1e-12)
    f_max, l0 = muscles.max_isometric_force[:, None], muscles.optimal_fiber_length[:, None]
    p = model.power(_state(muscles, a=0.5, v=-0.6, f_l=0.9, f_v=0.5, f_pe=0.1))
    np.testing.assert_allclose(p.terms["shortening"], 0.25 * f_max * (0.5 * 0.9 * 0.5 + 0.1) * 0.6 * l0, rtol=1e-12)
    p = model.power(_state(muscles, a=0.5, v=0.6, f_l=0.9, f_v=1.3, f_pe=0.1))
    np.testing.assert_allclose(p.terms["shortening"], 0.0)


@pytest.mark.parametrize("name", ["umberger2010", "bhargava2004"])
def test_safeguards_no_negative_total_and_minimum_heat(muscles, name):
    """Over random states: terms sum to the total, total ≥ 0, heat ≥ 1 W/kg; off, they can fail."""
    rng = np.random.default_rng(3)
    n = 400
    kw = dict(a=rng.uniform(0, 1, (4, n)), u=rng.uniform(0, 1, (4, n)), lt=rng.uniform(0.5, 1.5, (4, n)),
              v=rng.uniform(-6, 6, (4, n)), f_l=rng.uniform(0, 1, (4, n)), f_v=rng.uniform(0, 1.8, (4, n)))
    x = _state(muscles, **kw)
    model = E.get_metabolic_model(name)
    p = model.power(x)
    np.testing.assert_allclose(sum(p.terms.values()), p.total, rtol=1e-12, atol=1e-12)
    assert np.all(p.total >= -1e-9)
    heat = p.total - p.terms["mechanical_work"]
    assert np.all(heat >= model.muscle_mass(x) - 1e-9)
    raw = dataclasses.replace(model, forbid_negative_total=False, minimum_heat=False).power(x)
    assert np.any(raw.total < 0)   # the eccentric samples: the safeguards matter on this set
    np.testing.assert_allclose(raw.terms["minimum_heat"], 0.0)


@pytest.mark.parametrize("name", ["umberger2010", "bhargava2004"])
def test_new_models_are_continuous_at_zero_velocity(muscles, name):
    model = E.get_metabolic_model(name)
    eps = 1e-9
    lo = model.power(_state(muscles, a=0.5, v=-eps)).total
    hi = model.power(_state(muscles, a=0.5, v=eps)).total
    np.testing.assert_allclose(lo, hi, rtol=1e-6)


def test_negative_activation_costs_like_zero(muscles):
    for name in ("umberger2010", "bhargava2004"):
        model = E.get_metabolic_model(name)
        np.testing.assert_allclose(model.power(_state(muscles, a=-0.2)).total, model.power(_state(muscles, a=0.0)).total)


# --------------------------------------------------------------------------------------------
# the sweep's energy under every model (exotendon.energy_comparison, issue 14)
# --------------------------------------------------------------------------------------------
def test_comparison_reproduces_the_kernels_luo2022_power(default_sweep, default_calibration):
    """From the Dataset's fibre states alone, luo2022 gives back the kernel's metabolic power."""
    from exotendon import energy_comparison as C

    p = C.sweep_metabolic_power(default_sweep, default_calibration.muscles, "luo2022")
    np.testing.assert_allclose(p.total, default_sweep["metabolic_power"].transpose("stiffness", "muscle", "cycle").values,
                               rtol=1e-12, atol=1e-12)
    c = C.compare_metabolic_models(default_sweep, default_calibration.muscles)
    np.testing.assert_allclose(c["total_metabolic_energy_by_model"].sel(metabolic_model="luo2022").values,
                               default_sweep["total_metabolic_energy"].values, rtol=1e-12)
    assert set(c["metabolic_model"].values.tolist()) == {"luo2022", "umberger2010", "bhargava2004"}


def test_comparison_optimum_is_the_energy_minimum(default_sweep, default_calibration):
    """Per model, J* with the fine-grid refinement has no more energy than any grid point, and its
    change is against the model's own J = 0 energy."""
    from exotendon import energy_comparison as C
    from exotendon.stiffness_sweep import sweep

    c = C.compare_metabolic_models(default_sweep, default_calibration.muscles,
                                   refine=lambda g: sweep(default_calibration, stiffness=g))
    for m in c["metabolic_model"].values:
        row = c.sel(metabolic_model=m)
        e_star = float(row["optimal_metabolic_energy_by_model"])
        assert e_star <= float(row["total_metabolic_energy_by_model"].min()) + 1e-9
        e0 = float(row["metabolic_energy_at_zero_by_model"])
        assert float(row["optimal_change_percent_by_model"]) == pytest.approx(100 * (e_star / e0 - 1), rel=1e-9)
    # luo2022: the kernel's continuous optimum and the fine-grid one agree (0.5 N·m/rad grid)
    j_kernel = float(default_sweep["optimal_stiffness"])
    assert float(c["optimal_stiffness_by_model"].sel(metabolic_model="luo2022")) == pytest.approx(j_kernel, abs=0.5)


def test_selected_model_becomes_the_headline(default_sweep, default_calibration):
    from exotendon import energy_comparison as C
    from exotendon.stiffness_sweep import sweep_optimum

    out = C.with_metabolic_comparison(default_sweep, default_calibration.muscles, "umberger2010")
    assert out.attrs["metabolic_model"] == "umberger2010"
    row = out.sel(metabolic_model="umberger2010")
    np.testing.assert_allclose(out["total_metabolic_energy"].values, row["total_metabolic_energy_by_model"].values)
    np.testing.assert_allclose(out["metabolic_energy"].sum("muscle").values, out["total_metabolic_energy"].values, rtol=1e-12)
    assert sweep_optimum(out).stiffness == pytest.approx(float(row["optimal_stiffness_by_model"]))
    # the rate is the new total over stride time and mass, as the kernel's
    ratio = out["metabolic_rate"].values / out["total_metabolic_energy"].values
    np.testing.assert_allclose(ratio, default_sweep["metabolic_rate"].values / default_sweep["total_metabolic_energy"].values)
    # the kernel's own model is kept beside it
    np.testing.assert_allclose(out["total_metabolic_energy_by_model"].sel(metabolic_model="luo2022").values,
                               default_sweep["total_metabolic_energy"].values, rtol=1e-12)
    block = C.metabolic_models_summary(out)
    assert block["selected"] == "umberger2010" and set(block["models"]) == {"luo2022", "umberger2010", "bhargava2004"}
    with pytest.raises(ParameterError):
        C.with_metabolic_comparison(default_sweep, default_calibration.muscles, "umberger2003")


def test_metabolic_setting_is_read_from_toml(tmp_path):
    from exotendon.config import load_settings

    path = tmp_path / "s.toml"
    path.write_text('[model]\nmetabolic = "bhargava2004"\n')
    assert load_settings(path).model.metabolic == "bhargava2004"
    path.write_text('[model]\nmetabolic = "margaria1968"\n')
    with pytest.raises(Exception, match="metabolic"):
        load_settings(path)


def test_comparison_refuses_a_refine_of_other_settings(default_sweep, default_calibration):
    """A fine sweep of another redistribution does not reproduce the bracket energies: refused."""
    from exotendon import energy_comparison as C
    from exotendon.stiffness_sweep import sweep

    with pytest.raises(ParameterError, match="bracket"):
        C.compare_metabolic_models(default_sweep, default_calibration.muscles, refine=lambda g: sweep(
            default_calibration, stiffness=g, redistribution="static_optimization"))
