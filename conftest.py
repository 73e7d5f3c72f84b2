"""Root pytest set-up, shared by ``tests/`` and the doctests of ``src/exotendon``.

``shared_data`` is ``../shared/data`` (beside the repository; ``EXOTENDON_SHARED_DATA``
overrides it), the real gait datasets. Tests that need it take the ``shared_data`` fixture;
docstring examples that need it use the name ``shared_data``. Both are skipped with a clear
reason when the folder is absent, unless ``EXOTENDON_REQUIRE_SHARED_DATA=1`` (set by
``.ci/run``), in which case its absence is a failure.

``pyproject.toml`` puts ``src/exotendon`` on ``testpaths`` with ``--doctest-modules``, so every
docstring example runs as a test. The examples that call OpenSim (``exotendon/opensim/``) would make
OpenSim's logger write ``opensim.log`` into the working folder (the repository): a fixture
removes OpenSim's file sink before they run, as ``tests/validation/test_opensim*.py`` do, and
skips them when the optional ``opensim`` package is not installed.

The test process runs numpy's linear algebra on one thread (``OMP_NUM_THREADS=1`` unless
already set; see below).

Session fixtures shared by the test files (computed once per test session, and under pytest-xdist
once for *all* workers: ``session_cache``, below; the values are frozen or must be treated as
read-only):

- ``default_gait``: ``load_gait()``, the built-in cycle.
- ``default_calibration``: ``calibrate(load_gait())``, the default calibration (improved variant,
  seed 0; the same as ``exotendon run`` without a configuration, ~4 s).
- ``paper_anatomy_calibration``: ``calibrate(load_gait(), model=ModelSettings(anatomy="paper"))``,
  the paper's lever-arm model (improved variant, seed 0).
- ``rajagopal2016_calibration``: ``calibrate(read_gait(shared_data / "rajagopal2016_walk"))``,
  the default calibration of the rajagopal2016 cycle (needs ``shared_data``).
- ``degroote2016_short_calibration``: ``calibrate(load_gait(), CalibrationSettings(maxiter=20),
  model=ModelSettings(curves="degroote2016"))``, a short calibration with OpenSim's muscle
  curves (the OpenSim forward and metabolics cross-checks), and ``degroote2016_short_states``:
  its ``sweep(cal, [0.0, 30.0])``.
- ``quick_calibration``: ``calibrate(load_gait(), CalibrationSettings(popsize=4, maxiter=3))``, a
  short real calibration of the default model.
- ``paper_variant_calibration``: ``calibrate(load_gait(), variant="paper")`` (seed 0), the
  paper's 8-unknown calibration, the same computation as the docstring examples that call it
  (see the next item).
- The calibration fixtures above and the docstring examples share equivalent calls: every
  calibration goes through :func:`cached_calibrate` (:func:`tests.session_cache.cached_calibration`),
  which computes once per session each distinct *resolved* input (the gait and
  ``exotendon.calibration.api.resolved_inputs``: settings, starting muscles and geometry with
  every default resolved, as ``calibrate`` resolves them). Within a doctest that calls
  ``calibrate(``, ``calibrate_seeds(``, ``compare_variants(`` or ``sensitivity(``, the name
  ``calibrate`` of ``exotendon.calibration``, ``exotendon.calibration.api`` and
  ``exotendon.design`` goes through it; e.g. ``calibrate(load_gait(), variant="paper")`` of the
  examples, the seed 0 of ``calibrate_seeds(..., variant="paper")``, the sensitivity example's
  ``riener_edrich1999`` cell and ``paper_variant_calibration`` are one calibration. A call with
  a ``progress`` callback, or with inputs the fingerprint cannot read, runs as usual.
- ``default_sweep``: ``sweep(default_calibration)``, the default seed-redistribution sweep
  (0…1000 N·m/rad in steps of 10).
- ``default_sweep_static_optimization``: the same grid with ``redistribution="static_optimization"``.
- ``session_cache``: :class:`tests.session_cache.SessionCache` of this run: ``session_cache.get(key,
  compute)`` computes once per session for all xdist workers (the first worker to ask computes
  under a file lock in the session's base temp folder, the others load its pickle; nothing
  outlives the session). Test modules use it for their own expensive module fixtures.

Doctests of a module that cannot pass yet can be excluded here with ``collect_ignore``
(paths relative to this folder), e.g. ``collect_ignore = ["src/exotendon/cli.py"]``.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# One BLAS/OpenMP thread per test process (unless set otherwise): the model's linear algebra is
# small (a few muscles × one gait cycle), where starting threads costs more than it saves, and on
# a shared two-core machine the threads of BLAS oversubscribe it (test_muscle.py took 12 s instead
# of 2 s). Set here, before the first test imports numpy.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

collect_ignore: list[str] = []

REPO_ROOT = Path(__file__).resolve().parent
SHARED_DATA = Path(os.environ.get("EXOTENDON_SHARED_DATA", REPO_ROOT.parent / "shared" / "data"))
REQUIRE_ENV = "EXOTENDON_REQUIRE_SHARED_DATA"


def _shared_data_or_skip() -> Path:
    """``SHARED_DATA``; skip (or fail under ``EXOTENDON_REQUIRE_SHARED_DATA=1``) when absent."""
    if not SHARED_DATA.is_dir():
        reason = (
            f"the real gait datasets are not at {SHARED_DATA} "
            f"(set EXOTENDON_SHARED_DATA, or place shared/ beside the repository)"
        )
        if os.environ.get(REQUIRE_ENV) == "1":
            pytest.fail(f"{REQUIRE_ENV}=1 but {reason}")
        pytest.skip(reason)
    return SHARED_DATA


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """Path of ``../shared/data``; skip (or fail under CI) when it is absent."""
    return _shared_data_or_skip()


@pytest.fixture(autouse=True)
def _shared_data_in_doctests(request: pytest.FixtureRequest, doctest_namespace: dict) -> None:
    """Doctests naming ``shared_data``: give them the folder, or skip (fail under CI)."""
    if type(request.node).__name__ != "DoctestItem":
        return
    if any("shared_data" in ex.source for ex in request.node.dtest.examples):
        doctest_namespace["shared_data"] = _shared_data_or_skip()


@pytest.fixture(autouse=True)
def _opensim_doctests_without_log_file(request: pytest.FixtureRequest) -> None:
    """OpenSim doctests: skip without ``opensim``; otherwise no ``opensim.log`` in the cwd."""
    if type(request.node).__name__ != "DoctestItem" or request.node.path.parent.name != "opensim":
        return
    osim = pytest.importorskip("opensim", reason="the exotendon.opensim examples need OpenSim")
    osim.Logger.removeFileSink()


# ----------------------------------------------------------------------------- the default study


@pytest.fixture(scope="session")
def session_cache(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):
    """``session_cache.get(key, compute)``: computed once per session, for all xdist workers."""
    from tests.session_cache import SessionCache, session_folder

    return SessionCache(session_folder(request.config, tmp_path_factory.getbasetemp()))


@pytest.fixture(scope="session")
def default_gait():
    """``load_gait()``: the built-in default cycle (read once per session)."""
    from exotendon.gait import load_gait

    return load_gait()


@pytest.fixture(scope="session")
def default_calibration(session_cache, default_gait):
    """``calibrate(load_gait())``: the default calibration, computed once per session."""
    return cached_calibrate(session_cache, default_gait)


@pytest.fixture(scope="session")
def paper_anatomy_calibration(session_cache, default_gait):
    """``calibrate(load_gait(), model=ModelSettings(anatomy="paper"))``: the default calibration of
    the paper's lever-arm model (improved variant, seed 0), computed once per session."""
    from exotendon.calibration import ModelSettings

    return cached_calibrate(session_cache, default_gait, model=ModelSettings(anatomy="paper"))


@pytest.fixture(scope="session")
def rajagopal2016_calibration(session_cache, shared_data):
    """``calibrate(read_gait(shared_data / "rajagopal2016_walk"))``: the default calibration of the
    rajagopal2016 cycle (improved variant, seed 0), computed once per session."""
    from exotendon.readers import read_gait

    return cached_calibrate(session_cache, read_gait(shared_data / "rajagopal2016_walk"))


@pytest.fixture(scope="session")
def degroote2016_short_calibration(session_cache):
    """``calibrate(load_gait(), CalibrationSettings(maxiter=20), model=ModelSettings(curves="degroote2016"))``:
    a short calibration with OpenSim's muscle curves (the OpenSim forward-simulation and
    metabolics cross-checks compare OpenSim with exotendon on the same parameters, not the fit)."""
    from exotendon.calibration import CalibrationSettings, ModelSettings
    from exotendon.gait import load_gait

    return cached_calibrate(session_cache, load_gait(), CalibrationSettings(maxiter=20),
                            model=ModelSettings(curves="degroote2016"))


@pytest.fixture(scope="session")
def degroote2016_short_states(session_cache, degroote2016_short_calibration):
    """``sweep(degroote2016_short_calibration, [0.0, 30.0])``: its states at J = 0 and near the
    default cycle's optimum (30 N·m/rad)."""
    from exotendon.stiffness_sweep import sweep

    return session_cache.get("sweep-degroote2016-maxiter20-0-30",
                             lambda: sweep(degroote2016_short_calibration, [0.0, 30.0]))


@pytest.fixture(scope="session")
def quick_calibration(session_cache, default_gait):
    """``calibrate(load_gait(), CalibrationSettings(popsize=4, maxiter=3))``: a short real calibration
    of the default model (subject anatomy, improved variant, seed 0), computed once per session."""
    from exotendon.calibration import CalibrationSettings

    return cached_calibrate(session_cache, default_gait, CalibrationSettings(popsize=4, maxiter=3))


#: ``exotendon.calibration.api.calibrate`` itself (the doctest fixture below replaces the names).
_REAL_CALIBRATE: list = []


def _real_calibrate():
    if not _REAL_CALIBRATE:
        from exotendon.calibration import api

        _REAL_CALIBRATE.append(api.calibrate)
    return _REAL_CALIBRATE[0]


def cached_calibrate(session_cache, gait, *args, **kwargs):
    """``calibrate(gait, *args, **kwargs)``, computed once per session for every equivalent call
    (:func:`tests.session_cache.cached_calibration`: keyed by the gait and the resolved settings,
    starting muscles and geometry)."""
    from tests.session_cache import cached_calibration

    return cached_calibration(session_cache, _real_calibrate(), gait, *args, **kwargs)


@pytest.fixture(scope="session", autouse=True)
def _calibrate_itself():
    """Hold ``exotendon.calibration.api.calibrate`` before any test replaces the name."""
    _real_calibrate()


@pytest.fixture(scope="session")
def paper_variant_calibration(session_cache, default_gait):
    """``calibrate(load_gait(), variant="paper")`` (seed 0): the paper's calibration of the default
    cycle, computed once per session (with the docstring examples that make the same call)."""
    return cached_calibrate(session_cache, default_gait, variant="paper")


@pytest.fixture(autouse=True)
def _doctests_share_identical_calibrations(request: pytest.FixtureRequest):
    """Doctests that call ``calibrate(``: identical calls computed once per session (see the
    module docstring)."""
    if type(request.node).__name__ != "DoctestItem" or not any(
            name in ex.source for ex in request.node.dtest.examples
            for name in ("calibrate(", "calibrate_seeds(", "compare_variants(", "sensitivity(")):
        yield
        return
    import exotendon.calibration as package
    import exotendon.design as design
    from exotendon.calibration import api

    cache = request.getfixturevalue("session_cache")
    real = _real_calibrate()

    def calibrate(gait, *args, **kwargs):
        try:
            return cached_calibrate(cache, gait, *args, **kwargs)
        except TypeError as error:  # an input the fingerprint cannot read
            if "fingerprint" not in str(error):
                raise
            return real(gait, *args, **kwargs)

    with pytest.MonkeyPatch.context() as mp:
        # the name the examples import, and the names calibrate_seeds / compare_variants
        # (calibration.api) and sensitivity (design) call
        for module in (package, api, design):
            mp.setattr(module, "calibrate", calibrate)
        yield


@pytest.fixture(scope="session")
def default_sweep(session_cache, default_calibration):
    """``sweep(default_calibration)``: the default sweep (seed redistribution, 0:1000:10 N·m/rad)."""
    from exotendon.stiffness_sweep import sweep

    return session_cache.get("sweep-default", lambda: sweep(default_calibration))


@pytest.fixture(scope="session")
def default_sweep_static_optimization(session_cache, default_calibration):
    """``sweep(default_calibration, redistribution="static_optimization")`` (default grid)."""
    from exotendon.stiffness_sweep import sweep

    return session_cache.get("sweep-default-static-optimization",
                             lambda: sweep(default_calibration, redistribution="static_optimization"))


# ----------------------------------------------------------------------------- xdist scheduling
#
# ``--dist loadscope`` (pyproject addopts) sends each test module to one worker, so that its
# module fixtures (calibrations, OpenSim runs) are computed once. Refinements, for two
# workers that finish together:
#
# - the modules of SAME_WORKER that share an expensive session fixture (or numba kernels to
#   compile) are one unit of work;
# - the modules of SPLIT_BY_PARAMETER are split by the parameter of their module fixture (the
#   id in brackets): each anatomy of test_opensim_static_optimization.py is one unit of work, so
#   its two calibrations + OpenSim runs can go to two workers (a module fixture parametrized
#   over them is computed only for the parameters a worker runs);
# - the units of work are handed out heaviest first (HEAVY_MODULES: CPU seconds measured on
#   the shared 2-core machine; only the order matters), the light ones filling the end of the
#   run, instead of in order of their number of tests;
# - the second and later workers start with NO_JIT_FIRST, heavy units that never call the
#   compiled (numba) sweep kernels, while the first worker runs the heaviest units, which do: in
#   a fresh checkout (CI) the kernels are compiled once, by the first worker, into numba's cache
#   (``cache=True``, in the checkout), and the other workers load them from there instead of
#   compiling the same kernels at the same time (~8 CPU s per kernel family and worker).

#: Units of work (test modules, doctest modules, ``module[parameter]`` of SPLIT_BY_PARAMETER) by
#: CPU seconds of a run with warm numba caches (the order is what counts; measured on main dd46d25
#: (2026-12-17, issue 9), with the session cache of the root conftest; a session fixture's cost falls on the
#: first unit that asks for it). Unlisted units weigh 0 and keep
#: xdist's order, after these.
HEAVY_MODULES: dict[str, float] = {
    "tests/validation/test_opensim_forward.py": 4.1,  # two forward runs (CPodes; the CLI's is shared)
    "tests/validation/test_opensim_static_optimization.py[subject]": 7.7,  # calibration + OpenSim SO
    "tests/unit/test_plots.py": 9.4,  # with test_report.py: synthetic_figures
    "tests/unit/test_report.py": 1.0,
    "tests/validation/test_calibration_emg_validation.py": 9.8,  # five seeds
    "tests/unit/test_calibration.py": 9.2,
    "tests/validation/test_opensim_static_optimization.py[paper]": 5.6,
    "tests/integration/test_output_safety.py": 7.5,  # three `exotendon run` subprocesses
    "tests/integration/test_cli_end_to_end.py": 4.8,
    "tests/validation/test_anatomy_opensim.py[rajagopal2016]": 3.1,
    "tests/integration/test_bad_inputs.py": 2.5,  # the session's default calibration
    "tests/integration/test_report_browser.py": 6.0,  # default calibration + sweep, Chromium
    "tests/validation/test_anatomy_opensim.py[falisse2019_subject1]": 1.8,
    "tests/integration/test_cli.py": 5.0,
    # 2-worker dask cluster, population, sensitivity: ~18 CPU s, but weighted to run mid-run, once
    # the first worker has compiled the sweep kernels: run first in a fresh checkout, its two
    # dask workers compiled them again each (51 instead of 22 CPU s)
    "tests/integration/test_population_cluster.py": 3.8,
    "tests/unit/test_path_geometry.py": 2.1,
    "tests/unit/test_study.py": 3.6,
    "tests/validation/test_calibration_validation.py": 3.3,
    "tests/unit/test_design.py": 3.1,
    "src/exotendon/calibration/api.py": 2.3,  # doctests: calibrate, calibrate_seeds, compare_variants
    "tests/unit/test_population.py": 1.3,
    "tests/integration/test_opensim_cli.py": 2.1,
    "src/exotendon/design.py": 1.8,  # doctests: design_map, sensitivity
    "tests/unit/test_calibration_hybrid.py": 1.6,
    "tests/unit/test_stiffness_sweep.py": 1.6,
    "tests/unit/test_muscle_set.py": 1.5,
    "tests/unit/test_layers.py": 1.5,
    "src/exotendon/opensim/crosscheck.py": 1.4,
    "tests/unit/test_curves.py": 1.4,
    "tests/unit/test_calibration_no_emg.py": 0.6,
    "tests/unit/test_redistribution.py": 1.0,  # ~20 CPU s with a cold numba cache (SAME_WORKER)
    "tests/unit/test_so_kernel.py": 2.6,  # ~15 CPU s with a cold numba cache (SAME_WORKER)
    "tests/validation/test_datasets.py": 0.9,
    "tests/unit/test_sweep_reference.py": 0.7,
    "src/exotendon/stiffness_sweep.py": 0.7,
    "tests/validation/test_opensim_metabolics.py": 0.3,
}

#: Modules whose units of work are their module fixture's parameters.
SPLIT_BY_PARAMETER = frozenset({
    "tests/validation/test_opensim_static_optimization.py",  # calibration (anatomy)
    "tests/validation/test_anatomy_opensim.py",  # subject (the shared OpenSim model)
})

#: Modules that share an expensive session fixture run as one unit of work (one worker computes it).
SAME_WORKER = {
    "tests/unit/test_plots.py": "synthetic_figures",
    "tests/unit/test_report.py": "synthetic_figures",
    # numba: with a cold cache (a fresh checkout, CI) test_redistribution.py compiles the QP
    # kernels (~20 CPU s), ~8 s of them the static-optimization kernels that the subject's SO
    # sweep compiles too; in one unit (it runs first, tests/unit before tests/validation) they
    # are compiled once and early, not twice at once on two workers, nor as a 13-s tail at the
    # end of the run (measured on a fresh clone, 2026-12-16). ~1 CPU s with a warm cache.
    "tests/unit/test_redistribution.py": "tests/validation/test_opensim_static_optimization.py[subject]",
    # the same for the fused static-optimization kernels (_so_jit, issue 13): ~13 CPU s to
    # compile with a cold cache, ~2.6 s warm
    "tests/unit/test_so_kernel.py": "tests/validation/test_opensim_static_optimization.py[subject]",
}

#: Heavy units that call no compiled sweep kernel (calibrations, OpenSim path sampling): the
#: first units of the second and later workers, heaviest first (see above).
NO_JIT_FIRST = (
    "tests/validation/test_calibration_emg_validation.py",
    "tests/validation/test_calibration_validation.py",
    "tests/validation/test_anatomy_opensim.py[rajagopal2016]",
    "tests/validation/test_anatomy_opensim.py[falisse2019_subject1]",
)


@pytest.hookimpl(optionalhook=True)  # an xdist hook: unknown with -p no:xdist
def pytest_xdist_make_scheduler(config, log):
    """``--dist loadscope`` with SPLIT_BY_PARAMETER, heaviest-first and NO_JIT_FIRST (see above)."""
    if config.getvalue("dist") != "loadscope":
        return None
    from xdist.scheduler import LoadScopeScheduling

    class HeaviestFirstScopes(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            scope = super()._split_scope(nodeid)
            if scope in SAME_WORKER:
                return SAME_WORKER[scope]
            if scope in SPLIT_BY_PARAMETER and nodeid.endswith("]") and "[" in nodeid:
                return f"{scope}[{nodeid[nodeid.index('[') + 1:-1]}]"
            return scope

        @staticmethod
        def _weight(scope: str) -> float:
            modules = [scope] + [m for m, group in SAME_WORKER.items() if group == scope]
            return sum(HEAVY_MODULES.get(m, HEAVY_MODULES.get(m.split("[")[0], 0.0)) for m in modules)

        def _assign_work_unit(self, node) -> None:
            candidates = list(self.workqueue)
            first_node = min(self.nodes, key=lambda n: n.gateway.id)
            if node is not first_node and len(self.assigned_work.get(node, {})) < len(NO_JIT_FIRST):
                candidates = [scope for scope in candidates if scope in NO_JIT_FIRST] or candidates
            elif node is first_node:  # the first worker leaves NO_JIT_FIRST to the others while it can
                candidates = [scope for scope in candidates if scope not in NO_JIT_FIRST] or candidates
            heaviest = max(candidates, key=self._weight)  # the first of equals: xdist's order
            self.workqueue.move_to_end(heaviest, last=False)
            super()._assign_work_unit(node)

    return HeaviestFirstScopes(config, log)
