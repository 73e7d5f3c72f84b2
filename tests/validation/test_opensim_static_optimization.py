"""OpenSim's own static optimization of the EET sweep against ours (SPEC §5 "static_optimization").

One calibration per anatomy (``calibrate(load_gait(), model=ModelSettings(curves="degroote2016", tendon="rigid"))``
with the default subject anatomy — the exported model's paths are then its path polynomials —
and with ``anatomy="paper"``, the lever-arm model; our muscle curves are then OpenSim's
``DeGrooteFregly2016Muscle`` curves), exported with
``exotendon.opensim.to_osim`` and solved for J in {0, 200, 600} N·m/rad by OpenSim 4.6's
``StaticOptimization`` analysis (AnalyzeTool, activation exponent 2, use_muscle_physiology,
rigid tendon) on the same problem as ``sweep(..., redistribution="static_optimization")``: the
measured hip moment balanced by muscles + EET + passive joint moment, knee free. How the OpenSim
model is made to pose that problem: ``exotendon.opensim.static_optimization_model`` and docs/opensim.md.

Needs the optional ``opensim`` package (CI has it): the module is skipped without it.
"""

from __future__ import annotations

import numpy as np
import pytest

osim = pytest.importorskip("opensim")

from exotendon import geometry as geo  # noqa: E402
from exotendon import muscle  # noqa: E402
from exotendon import opensim as oi  # noqa: E402
from exotendon import spring  # noqa: E402
from exotendon.calibration import ModelSettings, calibrate  # noqa: E402
from exotendon.errors import ParameterError  # noqa: E402
from exotendon.gait import load_gait  # noqa: E402
from exotendon.names import MUSCLES  # noqa: E402
from exotendon.stiffness_sweep import sweep  # noqa: E402

STIFFNESS = (0.0, 200.0, 600.0)  # N·m/rad
#: Acceptance bound of the brief: per muscle, the MTU force within 2 % of its peak over the cycle.
FORCE_TOLERANCE = 0.02
#: OpenSim writes its result files with 8 significant digits; the spring moment is a product of
#: exact inputs, so it agrees to that precision [N·m].
SPRING_TOLERANCE = 1e-6
#: F_opt = (a F_opt) / a from OpenSim's files (values rounded to 1e-8), where a > 0.02.
OPTIMAL_FORCE_RTOL = 1e-6
#: Hip balance of OpenSim's answer vs the measured moment [N·m]: what is left is the small
#: segment inertia times the difference between OpenSim's spline accelerations and our
#: periodic-difference ones (~4e-3 N·m measured), far below the ~40 N·m hip moment.
BALANCE_TOLERANCE = 0.02
#: OpenSim's weak hip reserve takes this much at most where the muscles can balance [N·m].
RESERVE_TOLERANCE = 1e-3


@pytest.fixture(scope="module", autouse=True)
def _quiet_opensim():
    osim.Logger.removeFileSink()  # no opensim.log in the checkout
    level = osim.Logger.getLevelString()
    osim.Logger.setLevelString("error")  # SO's "optimization failed" at unreachable samples
    yield
    osim.Logger.setLevelString(level)


#: Per anatomy (issue 10): the default subject anatomy, and the paper's model (the default
#: before issue 10, whose numbers these checks were written for).
ANATOMIES = ("subject", "paper")
#: Smallest share of samples where the knee-balance QP is feasible. The paper model's 0.7 is
#: the number of the old default; the subject's anatomy (real knee moment arms of the rectus
#: femoris and hamstrings, no lever-arm freedom) balances the measured knee moment at fewer
#: samples (0.61 measured).
MIN_KNEE_BALANCE_FEASIBLE = {"paper": 0.7, "subject": 0.5}
#: Largest passive force / F_max that shows the passive path is exercised: 0.1 for the paper
#: model (old default); the subject's anatomy is much less passive (0.065 measured).
MIN_PASSIVE_SHARE = {"paper": 0.1, "subject": 0.05}


@pytest.fixture(scope="module", params=ANATOMIES)
def calibration(request):
    return calibrate(load_gait(), model=ModelSettings(curves="degroote2016", tendon="rigid", anatomy=request.param),
                     seed=0)


@pytest.fixture(scope="module")
def ours(calibration):
    return sweep(calibration, np.array(STIFFNESS), redistribution="static_optimization")


#: IPOPT iteration limit of the OpenSim runs here; the exporter's default is
#: ``SO_MAX_ITERATIONS`` = 200. Where the muscles cannot balance a sample (subject anatomy,
#: J = 200 and 600: 18 + 25 samples) IPOPT fails at any limit and its iterations there are
#: most of the run's CPU, while the point it stops at no longer moves. Measured 2026-12-17
#: (issue 9; OpenSim 4.6, both anatomies, J = 0, 200, 600), 80 against 200 and against 100 (the
#: limit before; 80 is ~0.6 CPU-s less, 200 ~8 CPU-s more):
#:
#: * every variable bit-identical (activations, forces, F_opt, spring moment, the samples OpenSim
#:   logs as failed, ...) except the hip and knee reserves at some of the samples OpenSim logs as
#:   failed at J = 200 and 600 (subject anatomy; 3 + 7 of them against 200, 1 + 3 against 100,
#:   there by 1e-8 N·m, one unit of the result file's 8 digits). No test reads a reserve there:
#:   they are compared only where OpenSim found a solution, and at the samples it logs at J = 0,
#:   which are unchanged;
#: * not lower: at 70 one activation of a failed sample moves (2.7e-7).
#:
#: So the comparisons are the same, and as strict, as with 200.
THEIRS_MAX_ITERATIONS = 80
#: IPOPT iteration limit of the knee-balance runs, per anatomy (issue 9). Measured 2026-12-16
#: against 100 (OpenSim 4.6, both anatomies, J = 0, 200, 600), at 50: on the paper's model every
#: variable is bit-identical; on the subject's anatomy the runs differ only at samples where our
#: knee-balance QP is infeasible (activations, forces, reserves and the failed flags at 36 of
#: them), which that test does not compare (for the subject it compares forces, reserves and the
#: knee balance only where our QP is feasible; for the paper's model the balance at every
#: sample, bit-identical). So the comparison is the same, and as strict, as with 100 (and 200).
#:
#: * paper's model: 50. Not lower: at 30 one sample changes (at 20 the 5 samples at J = 600
#:   where our QP is infeasible, which its balance check reads); its runs cost the same at 20.
#: * subject's anatomy: 20 (2026-12-17, ~0.5 CPU-s less than 50): against 50, activations,
#:   forces and both reserves bit-identical at every sample where our QP is feasible, the only
#:   samples its comparison reads; they differ at infeasible ones. Not lower: at 15 still
#:   identical, at 10 ~25 feasible samples per J move.
THEIRS_KNEE_BALANCE_MAX_ITERATIONS = {"paper": 50, "subject": 20}


@pytest.fixture(scope="module")
def theirs(calibration, tmp_path_factory):
    return oi.opensim_stiffness_sweep(calibration, STIFFNESS, directory=tmp_path_factory.mktemp("opensim_so"),
                                      max_iterations=THEIRS_MAX_ITERATIONS)


def test_mtu_force_matches_opensim_static_optimization(ours, theirs, record_property):
    """Per muscle and J: max |F_OpenSim − F_ours| over the cycle <= 2 % of the muscle's peak."""
    ours_f = ours["mtu_force"].transpose("stiffness", "muscle", "cycle").values
    theirs_f = theirs["mtu_force"].transpose("stiffness", "muscle", "cycle").values
    peak = np.max(np.abs(ours_f), axis=-1)
    rel = np.max(np.abs(theirs_f - ours_f), axis=-1) / peak
    for k_index, k in enumerate(STIFFNESS):
        for i, m in enumerate(MUSCLES):
            record_property(f"max_force_diff_pct_J{k:g}_{m}", float(100 * rel[k_index, i]))
            print(f"J={k:g} {m}: max |dF| = {100 * rel[k_index, i]:.4f} % of peak "
                  f"{peak[k_index, i]:.1f} N")
    assert np.all(peak > 0)
    assert np.all(rel <= FORCE_TOLERANCE), rel
    ours_a = ours["activation"].transpose("stiffness", "muscle", "cycle").values
    assert np.max(np.abs(theirs["activation"].values - ours_a)) < FORCE_TOLERANCE


def test_knee_balance_mode_matches_opensim_where_feasible(calibration, tmp_path,
                                                         record_property):
    """knee_balance=True vs OpenSim with the measured knee moment prescribed (tibia/femur torque
    pair, weak knee reserve): same forces wherever our QP is feasible. Where it is not, the two
    differ by design (ours: hip-priority projection; OpenSim: least squares on two reserves)."""
    ours_k = sweep(calibration, np.array(STIFFNESS), redistribution="static_optimization",
                   knee_balance=True)
    theirs_k = oi.opensim_stiffness_sweep(calibration, STIFFNESS, knee_balance=True,
                                          directory=tmp_path,
                                          max_iterations=THEIRS_KNEE_BALANCE_MAX_ITERATIONS[calibration.settings.anatomy])
    feasible = ours_k["feasible"].values
    assert feasible.mean() > MIN_KNEE_BALANCE_FEASIBLE[calibration.settings.anatomy]
    f_ours = ours_k["mtu_force"].transpose("stiffness", "muscle", "cycle").values
    f_theirs = theirs_k["mtu_force"].values
    peak = np.max(np.abs(f_ours), axis=-1)
    for k_index, k in enumerate(STIFFNESS):
        ok = feasible[k_index]
        rel = np.max(np.abs(f_theirs[k_index][:, ok] - f_ours[k_index][:, ok]), axis=-1)
        rel = rel / peak[k_index]
        for i, m in enumerate(MUSCLES):
            record_property(f"knee_balance_max_force_diff_pct_J{k:g}_{m}", float(100 * rel[i]))
        print(f"knee balance J={k:g}: max |dF| % of peak "
              f"{np.round(100 * rel, 4).tolist()} ({(~ok).sum()} infeasible samples)")
        assert np.all(rel <= FORCE_TOLERANCE)
        assert np.all(np.abs(theirs_k["hip_reserve"].values[k_index][ok]) < RESERVE_TOLERANCE)
        assert np.all(np.abs(theirs_k["knee_reserve"].values[k_index][ok]) < 10 * RESERVE_TOLERANCE)
        # OpenSim's knee balance: Σ U_knee F + reserve = measured knee moment x mass
        run = theirs_k.isel(stiffness=k_index)
        knee = np.sum(run["knee_moment_arm"].values * run["mtu_force"].values, axis=0)
        target = calibration.gait.knee_moment * calibration.settings.model_mass
        # the paper model: at every sample; the subject anatomy: where our QP is feasible (at
        # one sample where neither can balance, J = 200, OpenSim's optimizer stops 5 N·m short)
        where = ok if calibration.settings.anatomy == "subject" else slice(None)
        np.testing.assert_allclose((knee + run["knee_reserve"].values)[where], target[where], rtol=0,
                                   atol=BALANCE_TOLERANCE)


def test_spring_moment_in_opensim_equals_ours_at_every_sample(calibration, ours, theirs):
    """The ``eet`` force OpenSim applied along the cycle is eq. (20) with our sign."""
    hip = calibration.gait.hip_angle
    expected = spring.spring_moments(np.array(STIFFNESS), hip)
    np.testing.assert_allclose(theirs["spring_moment"].values, expected, rtol=0,
                               atol=SPRING_TOLERANCE)
    np.testing.assert_allclose(ours["assistance_moment"].values, expected, rtol=0, atol=1e-12)
    assert np.max(theirs["spring_moment"].values[2]) > 100.0  # J = 600 really engages


def test_opensim_muscle_forces_are_our_degroote_rigid_coefficients(calibration, theirs):
    """OpenSim's F_opt (calcInextensibleTendonActiveFiberForce) = our A = F_max f_L f_V cos α,
    and its passive fiber force = our P, with our degroote2016 curves and our MTU kinematics."""
    gait, g = calibration.gait, calibration.geometry
    lmt = geo.mtu_length(gait.hip_angle, gait.knee_angle, g)
    vmt = geo.mtu_velocity(gait.hip_angle, gait.knee_angle, gait.hip_velocity,
                           gait.knee_velocity, g)
    k = muscle.rigid_force_coefficients(lmt, vmt, calibration.muscles.arrays(),
                                        curves="degroote2016",
                                        pennation=calibration.settings.pennation)
    fmax = calibration.muscles.arrays().max_isometric_force[:, None]
    for k_index in range(len(STIFFNESS)):
        passive = theirs["passive_force"].values[k_index]
        np.testing.assert_allclose(passive, k.passive, rtol=0, atol=1e-9 * fmax.max())
        fopt = theirs["optimal_force"].values[k_index]
        used = np.isfinite(fopt)
        assert used.sum() > 50  # many samples with a > 0.02
        np.testing.assert_allclose(fopt[used], k.active[used], rtol=OPTIMAL_FORCE_RTOL)
    # the passive force matters in this comparison
    assert np.max(k.passive / fmax) > MIN_PASSIVE_SHARE[calibration.settings.anatomy]


def test_opensim_balances_the_measured_hip_moment(calibration, theirs):
    """Σ U F + M_J + M_p + reserve = M_hu × mass in OpenSim's answer (to the inertia residual),
    at every sample where OpenSim's optimizer found a solution (it logs the others itself)."""
    mass = calibration.settings.model_mass
    target = calibration.gait.hip_moment * mass
    for k_index in range(len(STIFFNESS)):
        run = theirs.isel(stiffness=k_index)
        solved = ~run["optimizer_failed"].values
        muscles = np.sum(run["hip_moment_arm"].values * run["mtu_force"].values, axis=0)
        total = muscles + run["spring_moment"].values + theirs["passive_moment"].values
        np.testing.assert_allclose((total + run["hip_reserve"].values)[solved], target[solved], rtol=0,
                                   atol=BALANCE_TOLERANCE)


def test_opensim_fails_only_where_muscles_saturate(ours, theirs):
    """OpenSim's IPOPT logs "could not find a solution" (against its 0.1 N·m reserve) only at
    samples where our QP puts at least two muscles on an activation bound (the edge of the
    reachable set, where our shortfall is or starts); at J = 0 only where its answer is ours (issue 11: on the
    issue-11 calibration of the subject anatomy it logs 19 samples at J = 200 and 27 at J = 600,
    against 15 and 25 that our QP flags unreachable)."""
    failed = theirs["optimizer_failed"].values
    a = ours["activation"].values  # (stiffness, muscle, cycle)
    on_bound = np.sum((a <= 1e-6) | (a >= 1.0 - 1e-6), axis=1)
    assert np.all(on_bound[failed] >= 2)
    # At J = 0 every sample is reachable (our QP: feasible everywhere). Since issue 13's
    # optimizer, on the paper's model IPOPT logs "Restoration failed" at two late-stance samples
    # (38, 40 % GC) where both flexors sit at a = 0, yet the point it returns is ours there
    # (|Δa| 5e-8, reserve 6e-6 N·m): a log at a degenerate, bound-active solution, not a
    # failure to balance. So at J = 0 a logged sample must still carry our answer.
    j0 = list(STIFFNESS).index(0.0)
    assert ours["feasible"].values[j0].all()
    logged = failed[j0]
    theirs_a = theirs["activation"].values[j0]
    assert np.all(np.abs(theirs_a[:, logged] - a[j0][:, logged]) <= 1e-6)
    assert np.all(np.abs(theirs["hip_reserve"].values[j0][logged]) <= RESERVE_TOLERANCE)


def test_unreachable_hip_moment_is_the_same_in_both(ours, theirs):
    """Where our QP flags a sample infeasible, OpenSim's weak hip reserve carries our shortfall
    (the muscles at their bounds); elsewhere the reserve is ~0."""
    feasible = ours["feasible"].values
    shortfall = ours["shortfall"].values
    reserve = theirs["hip_reserve"].values
    solved = ~theirs["optimizer_failed"].values  # test_opensim_fails_only_where_muscles_saturate
    # where one of our muscles sits on its upper bound, OpenSim's reserve (an actuator in its
    # cost) trades against the free muscles and is not ~0 (1.2e-3 N·m at J = 200, 43 % of the
    # cycle, on the issue-11 calibration): those samples are compared by force elsewhere
    free = ~np.any(ours["activation"].values >= 1.0 - 1e-6, axis=1)
    assert np.all(np.abs(reserve[feasible & solved & free]) < RESERVE_TOLERANCE)
    unreachable = ~feasible & solved
    np.testing.assert_allclose(reserve[unreachable], shortfall[unreachable], rtol=1e-3, atol=1e-2)
    print(f"infeasible samples per J: {(~feasible).sum(axis=-1).tolist()}")


def test_to_osim_exports_a_real_calibration(calibration, tmp_path):
    """to_osim on a calibrate() result: parameters, exact path lengths / moment arms, the EET."""
    theta_e = 0.05
    path = oi.to_osim(calibration, tmp_path / "cal.osim", stiffness=200.0,
                      engagement_angle=theta_e)
    model = oi.load_model(path)
    arrays = calibration.muscles.arrays()
    muscles = model.getMuscles()
    for i, name in enumerate(MUSCLES):
        mus = osim.DeGrooteFregly2016Muscle.safeDownCast(muscles.get(name))
        assert mus.get_max_isometric_force() == pytest.approx(arrays.max_isometric_force[i],
                                                              rel=1e-15)
        assert mus.get_optimal_fiber_length() == pytest.approx(arrays.optimal_fiber_length[i],
                                                               rel=1e-15)
        assert mus.get_tendon_slack_length() == pytest.approx(arrays.tendon_slack_length[i],
                                                              rel=1e-15)
        assert mus.get_ignore_tendon_compliance()  # calibration.settings.tendon == "rigid"
    gait = calibration.gait
    kin = oi.path_kinematics(model, gait.hip_angle, gait.knee_angle,
                             hip_velocity=gait.hip_velocity, knee_velocity=gait.knee_velocity)
    g = calibration.geometry
    np.testing.assert_allclose(kin["mtu_length"].values,
                               geo.mtu_length(gait.hip_angle, gait.knee_angle, g),
                               rtol=0, atol=1e-12)
    arms = geo.moment_arms(gait.hip_angle, gait.knee_angle, g)
    np.testing.assert_allclose(kin["hip_moment_arm"].values, arms.hip, rtol=0, atol=1e-12)
    np.testing.assert_allclose(kin["knee_moment_arm"].values, arms.knee, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        kin["mtu_velocity"].values,
        geo.mtu_velocity(gait.hip_angle, gait.knee_angle, gait.hip_velocity,
                         gait.knee_velocity, g), rtol=0, atol=1e-12)
    np.testing.assert_allclose(kin["spring_moment"].values,
                               spring.spring_moments(200.0, gait.hip_angle, theta_e),
                               rtol=1e-14, atol=1e-12)


def test_write_opensim_results_on_a_real_sweep(ours, tmp_path):
    """A real sweep Dataset round-trips through OpenSim tables (.mot kinematics, .sto per J)."""
    files = oi.write_opensim_results(ours, tmp_path)
    kin = osim.TimeSeriesTable(str(files.kinematics))
    assert kin.getTableMetaDataAsString("inDegrees") == "yes"
    np.testing.assert_allclose(np.array(kin.getIndependentColumn()), ours["time"].values,
                               rtol=0, atol=1e-12)
    for name, var in ((oi.HIP_COORDINATE, "hip_angle"), (oi.KNEE_COORDINATE, "knee_angle")):
        deg = kin.getDependentColumn(name).to_numpy()
        np.testing.assert_allclose(np.radians(deg), ours[var].values, rtol=1e-7, atol=1e-12)
    assert sorted(files.forces) == list(STIFFNESS)
    for k_index, k in enumerate(STIFFNESS):
        act = osim.TimeSeriesTable(str(files.activations[k]))
        frc = osim.TimeSeriesTable(str(files.forces[k]))
        for i, m in enumerate(MUSCLES):
            a = act.getDependentColumn(f"/forceset/{m}/activation").to_numpy()
            f = frc.getDependentColumn(m).to_numpy()
            run = ours.isel(stiffness=k_index).sel(muscle=m)
            np.testing.assert_allclose(a, run["activation"].values, rtol=1e-7, atol=1e-12)
            np.testing.assert_allclose(f, run["mtu_force"].values, rtol=1e-7, atol=1e-9)


def test_static_optimization_needs_a_rigid_tendon_export(tmp_path):
    """OpenSim's SO uses the state's fiber for a compliant muscle: refuse it, do not pretend."""
    spec = oi.OsimModelSpec.example()  # compliant
    t = np.arange(8) * 0.1
    with pytest.raises(ParameterError, match="rigid"):
        oi.static_optimization_model(spec, t, np.zeros(8))
    with pytest.raises(ParameterError, match="rigid"):
        oi.opensim_static_optimization(spec, time=t, hip_angle=0.1, knee_angle=0.2,
                                       hip_velocity=0.0, knee_velocity=0.0, hip_moment=1.0,
                                       passive_moment=0.0, directory=tmp_path)


def test_static_optimization_options_and_keyword_count():
    """The knobs live in a frozen options object; the function takes at most 8 keywords."""
    import dataclasses
    import inspect

    options = oi.StaticOptimizationOptions()
    assert (options.name, options.knee_moment) == ("so", None)
    assert options.convergence_criterion == oi.SO_CONVERGENCE_CRITERION
    assert options.max_iterations == oi.SO_MAX_ITERATIONS
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.name = "x"
    with pytest.raises(ParameterError, match="name = 'a/b'"):
        oi.StaticOptimizationOptions(name="a/b")
    with pytest.raises(ParameterError, match="max_iterations = 0"):
        oi.StaticOptimizationOptions(max_iterations=0)
    params = inspect.signature(oi.opensim_static_optimization).parameters
    keyword = [p for p in list(params.values())[2:] if p.kind is not inspect.Parameter.POSITIONAL_ONLY]
    assert len(keyword) <= 8
