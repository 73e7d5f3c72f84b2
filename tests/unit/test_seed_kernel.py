"""The seed kernel's bookkeeping (issue 13: exotendon._seed_iteration, exotendon._seed_jit) is exact.

The seed iteration evaluates the fiber state only of the cells whose force moved from the
calibration's (every other cell keeps the J-independent template), re-runs the bounded rule only
where its a = 1 bounds changed (and skips a sample whose result provably does not depend on them),
and works through the stiffness rows in blocks. None of that may change a bit:

* the kernel is the seed iteration written out densely in NumPy (the rule at every sample of
  every row still iterating, the a = 1 force of every cell), for both tendons, both pennation
  models and both curve sets;
* the reported fiber state is the compiled inverse dynamics (``FiberPass.state``, itself
  tests/unit/test_fiber_jit.py's reference) at the kernel's own forces, ``array_equal``;
* the template is ``FiberPass.state`` at the calibration's forces, and its a = 1 force the
  force-range relation F = cos α F_max (f_PE + f_L f_V);
* the rule's certificate never skips a sample whose result would change (random instances,
  the bounds moved a little and a lot), and ``seed_rows`` is the rule without it;
* blocks of one stiffness row give the answers of the default blocks, bit for bit, on the
  calibration stored in tests/data (tests/unit/test_sweep_reference.py pins the answers).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exotendon import _sweep_jit, _sweep_kernel
from exotendon._seed_iteration import cell_lists
from exotendon.muscle import ACTIVE_MULTIPLIER_FLOOR
from exotendon.redistribution import UNMET
from exotendon.spring import LinearTorsionalSpring
from tests.stored_calibration import stored_sweep_calibration

FIELDS = ("activation", "tendon_length", "fiber_length", "fiber_velocity", "fiber_power", "mtu_power",
          "metabolic_power")


@pytest.fixture(scope="module")
def model():
    return _sweep_kernel.sweep_model(stored_sweep_calibration())


def spring_moments(model, grid):
    return np.asarray(LinearTorsionalSpring().moment(model.hip, np.asarray(grid, dtype=float)), dtype=float)


@pytest.fixture(scope="module")
def result(model):
    return _sweep_kernel.seed_kernel(model, spring_moments(model, np.linspace(0.0, 1000.0, 41)))


def test_state_is_the_inverse_dynamics_at_the_kernels_forces(model, result):
    fibers = _sweep_kernel.fiber_pass(model)
    with np.errstate(all="ignore"):
        ref = fibers.state(result["force"])
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(result["state"], name), getattr(ref, name), err_msg=name)
    a = ref.activation
    in_bounds = np.all((a >= -_sweep_kernel.ACTIVATION_TOLERANCE) & (a <= 1.0 + _sweep_kernel.ACTIVATION_TOLERANCE),
                       axis=-2)
    np.testing.assert_array_equal(result["feasible"],
                                  in_bounds & (np.abs(result["shortfall"]) <= _sweep_kernel.BALANCE_TOLERANCE))
    # the spring moves most forces at the samples where it acts, none at J = 0
    assert np.array_equal(result["force"][0], model.base_force)
    assert np.mean(result["force"][1:] != model.base_force) > 0.2


def test_template_is_the_state_at_the_calibration_forces(model):
    fibers = _sweep_kernel.fiber_pass(model)
    template = _sweep_kernel.seed_rule(model).template
    with np.errstate(all="ignore"):
        ref = fibers.state(model.base_force[None])
    for row, name in enumerate(FIELDS):
        np.testing.assert_array_equal(template.state[row], getattr(ref, name)[0], err_msg=name)
    cos_a, fl, fpe, fv = (template.state[r] for r in (7, 8, 9, 10))
    np.testing.assert_array_equal(fibers.passive(model.base_force), cos_a * fibers.fmax[:, None] * fpe)
    scale = cos_a * fibers.fmax[:, None]
    denom = fl * fv
    denom = np.where(np.abs(denom) < ACTIVE_MULTIPLIER_FLOOR, ACTIVE_MULTIPLIER_FLOOR, denom)
    np.testing.assert_array_equal(template.high, scale * fpe + scale * denom)


def _instances(rng, k, n):
    """Random rule inputs (2 flexors, 2 extensors): baseline inside its range, spring moments ≥ 0."""
    base = np.empty((4, n))
    base[:2] = rng.uniform(5.0, 40.0, (2, n))
    base[2:] = -rng.uniform(5.0, 40.0, (2, n))
    low = np.empty((4, n))
    low[:2] = base[:2] - rng.uniform(0.5, 5.0, (2, n))
    low[2:] = base[2:] + rng.uniform(0.5, 5.0, (2, n))
    high = np.empty((k, 4, n))
    high[:, :2] = base[:2] + rng.uniform(1.0, 60.0, (k, 2, n))
    high[:, 2:] = base[2:] - rng.uniform(1.0, 60.0, (k, 2, n))
    m_j = rng.uniform(0.0, 150.0, (k, n)) * (rng.random((k, n)) < 0.8)
    return base, low, high, m_j


def _rule(rows, dirty, m_j, base, low, high, moment, shortfall, branch, cert, given):
    none = np.empty((0, 0, 0))
    _sweep_jit.seed_pass(rows, dirty, m_j, base, low, np.ones_like(base), high, np.array([0, 1]), np.array([2, 3]),
                         UNMET, moment, shortfall, branch, np.empty((0, 0)), np.empty((0, 0)), base,
                         np.ones(4), none, False, np.zeros(m_j.shape[0]), np.zeros(m_j.shape[0], dtype=np.int64),
                         cell_lists(4, 1), np.empty(0), 0, cert, given)  # the sweep's layout: one compiled copy


@pytest.mark.parametrize("scale", [1e-9, 1e-3, 0.3, 3.0])
def test_rule_certificate_never_skips_a_changed_result(scale):
    rng = np.random.default_rng(7)
    k, n = 40, 200
    base, low, high, m_j = _instances(rng, k, n)
    rows = np.arange(k)
    moment, shortfall, branch = np.empty((k, 4, n)), np.empty((k, n)), np.empty((k, n), dtype=np.int8)
    cert, given = np.zeros((k, n), dtype=np.bool_), np.empty((k, 4, n))
    _rule(rows, np.ones((k, n), dtype=np.bool_), m_j, base, low, high, moment, shortfall, branch, cert, given)
    assert 0.1 < cert.mean() < 0.95  # both kinds of sample are exercised
    # move the a = 1 moments (the extensors' towards and beyond their caps too) and re-run with
    # the certificates, against a fresh evaluation without them
    moved = high * (1.0 + scale * rng.uniform(-1.0, 1.0, high.shape))
    _rule(rows, np.ones((k, n), dtype=np.bool_), m_j, base, low, moved, moment, shortfall, branch, cert, given)
    fresh = np.empty_like(moment), np.empty_like(shortfall), np.empty_like(branch)
    _rule(rows, np.ones((k, n), dtype=np.bool_), m_j, base, low, moved, *fresh, np.empty((0, 0), dtype=np.bool_),
          np.empty((0, 0, 0)))
    for got, want in zip((moment, shortfall, branch), fresh):
        np.testing.assert_array_equal(got, want)


def test_seed_rows_is_the_rule():
    rng = np.random.default_rng(3)
    base, low, high, m_j = _instances(rng, 1, 500)
    new, shortfall, _, _, branch = _sweep_jit.seed_rows(base, m_j[0], low, high[0], np.array([0, 1]),
                                                        np.array([2, 3]), UNMET)
    moment, sf, br = np.empty((1, 4, 500)), np.empty((1, 500)), np.empty((1, 500), dtype=np.int8)
    _rule(np.zeros(1, dtype=np.int64), np.ones((1, 500), dtype=np.bool_), m_j, base, low, high, moment, sf, br,
          np.empty((0, 0), dtype=np.bool_), np.empty((0, 0, 0)))
    np.testing.assert_array_equal(new, moment[0])
    np.testing.assert_array_equal(shortfall, sf[0])
    np.testing.assert_array_equal(branch, br[0])


def test_blocks_do_not_change_the_answers(model, result, monkeypatch):
    m_j = spring_moments(model, np.linspace(0.0, 1000.0, 41))
    monkeypatch.setattr(_sweep_kernel, "SEED_BLOCK_CELLS", model.base_force.size)  # one row per block
    rowwise = _sweep_kernel.seed_kernel(model, m_j)
    assert rowwise["iterations"] == result["iterations"]
    for key in ("moment", "force", "feasible", "converged", "shortfall", "residual", "branch"):
        np.testing.assert_array_equal(rowwise[key], result[key], err_msg=key)
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(rowwise["state"], name), getattr(result["state"], name), err_msg=name)


def test_reused_scratch_gives_the_same_answers(model, result):
    """The model lends one scratch to its kernel calls (stamps, flags and lists of earlier calls in
    it): a smaller call in between and the same call again change nothing."""
    _sweep_kernel.seed_kernel(model, spring_moments(model, [0.0, 250.0, 900.0]))
    again = _sweep_kernel.seed_kernel(model, spring_moments(model, np.linspace(0.0, 1000.0, 41)))
    for key in ("moment", "force", "feasible", "shortfall", "residual", "branch"):
        np.testing.assert_array_equal(again[key], result[key], err_msg=key)
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(again["state"], name), getattr(result["state"], name), err_msg=name)


def reference_range(fibers, force):
    """F(a = 1) and the activation of ``force`` (K, M, N) at its own fiber state, in NumPy (the
    relation tests/unit/test_fiber_jit.py checks the compiled passes against)."""
    from exotendon.muscle import MIN_FIBER_PROJECTION
    from exotendon.numerics import periodic_derivative

    c = fibers.curves.curves
    fmax, l0, ls, h = (x[:, None] for x in (fibers.fmax, fibers.l0, fibers.ls, fibers.height))
    if fibers.compliant:
        lt = ls * (1.0 + c.tendon_force_length_inverse(np.maximum(force / fmax, 0.0)) / fibers.strain_scale[:, None])
    else:
        lt = ls
    x = np.maximum(fibers.lmt - lt, MIN_FIBER_PROJECTION * l0)
    lm = np.hypot(x, h)
    cos_a = x / lm
    vm = periodic_derivative(lm, fibers.step * fibers.lmt.shape[1]) if fibers.compliant else cos_a * fibers.vmt
    denom = c.active_force_length(lm / l0) * c.force_velocity(-vm / fibers.vmax[:, None])
    denom = np.where(np.abs(denom) < ACTIVE_MULTIPLIER_FLOOR, ACTIVE_MULTIPLIER_FLOOR, denom)
    passive = cos_a * fmax * c.passive_force_length(lm / l0)
    active = cos_a * fmax * denom
    return passive + active, (force - passive) / active


def dense_seed_iteration(model, m_j):
    """The seed iteration of _sweep_kernel.seed_kernel written out densely in NumPy: the rule
    (seed_rows) at every sample of every row still iterating, the a = 1 force of every cell."""
    k, n = m_j.shape
    m = model.base_force.shape[0]
    fibers = _sweep_kernel.fiber_pass(model)
    seed = _sweep_kernel.seed_rule(model)
    force = np.broadcast_to(model.base_force, (k, m, n)).copy()
    moment = np.broadcast_to(model.base_moment, (k, m, n)).copy()
    shortfall, branch, change = np.zeros((k, n)), np.zeros((k, n), dtype=np.int8), np.zeros(k)
    high = np.broadcast_to(seed.template.high, (k, m, n)).copy()
    rows = np.flatnonzero(np.any(m_j != 0.0, axis=-1))
    iterations = 0
    with np.errstate(all="ignore"):
        for iterations in range(1, _sweep_kernel.SEED_MAX_ITERATIONS + 1):
            if rows.size == 0:
                break
            tile = lambda x: np.moveaxis(np.broadcast_to(x, (rows.size, m, n)), 1, 0).reshape(m, -1)  # noqa: E731
            new, sf, _, _, br = _sweep_jit.seed_rows(tile(model.base_moment), m_j[rows].reshape(-1),
                                                     tile(seed.low_moment), tile(model.arm_hip * high[rows]),
                                                     seed.fi, seed.ei, UNMET)
            new = np.moveaxis(new.reshape(m, rows.size, n), 0, 1)
            moment[rows], shortfall[rows], branch[rows] = new, sf.reshape(rows.size, n), br.reshape(rows.size, n)
            f_new = model.base_force + (new - model.base_moment) / model.arm_hip
            change[rows] = np.max(np.abs(f_new - force[rows]), axis=(-2, -1))
            force[rows] = f_new
            hi, a = reference_range(fibers, force[rows])
            old = high[rows]
            plain = iterations <= _sweep_kernel.SEED_PLAIN_ITERATIONS
            high[rows] = np.where(plain | (hi < old) | np.isnan(hi), hi, old)
            violation = np.max(np.where(np.isnan(a), a, np.maximum(-a, a - 1.0)), axis=(-2, -1))
            done = ((change[rows] <= _sweep_kernel.SEED_FORCE_TOLERANCE)
                    & (violation <= _sweep_kernel.ACTIVATION_TOLERANCE))
            rows = rows[~done]
            if rows.size == 0:
                break
    return {"force": force, "moment": moment, "shortfall": shortfall, "branch": branch, "residual": change,
            "iterations": iterations}


VARIANTS = [("compliant", "none", "luo2022"), ("rigid", "none", "luo2022"),
            ("compliant", "constant_thickness", "luo2022"), ("compliant", "none", "degroote2016")]


@pytest.mark.parametrize("tendon, pennation, curves", VARIANTS)
def test_kernel_is_the_dense_iteration_bit_for_bit(model, tendon, pennation, curves):
    """Evaluating only what moved (and the rule's certificate, the blocks) is exact: the kernel's
    forces, moments, shortfall, branches, residuals and iteration count are the dense iteration's,
    and its fiber state is the inverse dynamics at those forces; for both tendons, both pennation
    models and both curve sets."""
    from exotendon.curves import get_curve_set

    variant = dataclasses.replace(model, tendon=tendon, pennation=pennation, curves=get_curve_set(curves),
                                  cache={})
    m_j = spring_moments(variant, [0.0, 10.0, 60.0, 200.0, 450.0, 1000.0])
    got = _sweep_kernel.seed_kernel(variant, m_j)
    want = dense_seed_iteration(variant, m_j)
    assert got["iterations"] == want["iterations"]
    for key in ("force", "moment", "shortfall", "branch", "residual"):
        np.testing.assert_array_equal(got[key], want[key], err_msg=key)
    with np.errstate(all="ignore"):
        ref = _sweep_kernel.fiber_pass(variant).state(got["force"])
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(got["state"], name), getattr(ref, name), err_msg=name)


def test_kernel_is_the_dense_iteration_with_seven_muscles(model):
    """Nothing assumes four muscles or two per group: three flexors and four extensors (copies of
    the calibrated ones, with their forces scaled) give the dense iteration's answers bit for bit."""
    idx = [0, 1, 2, 3, 0, 3, 2]
    arr, roles = model.arrays, model.roles

    def pick(x):
        return np.asarray(x)[idx] if np.ndim(x) == 1 and np.size(x) == 4 else x

    arrays = dataclasses.replace(arr, **{f.name: pick(getattr(arr, f.name)) for f in dataclasses.fields(arr)})
    roles = dataclasses.replace(roles, names=tuple(f"{roles.names[i]}{j}" for j, i in enumerate(idx)),
                                hip_action=tuple(roles.hip_action[i] for i in idx),
                                crosses_knee=roles.crosses_knee[idx])
    scale = np.array([1.0, 1.0, 1.0, 1.0, 0.7, 0.5, 1.3])[:, None]
    force = model.base_force[idx] * scale
    seven = dataclasses.replace(model, arrays=arrays, roles=roles, arm_hip=model.arm_hip[idx],
                                arm_knee=model.arm_knee[idx], lmt=model.lmt[idx], vmt=model.vmt[idx],
                                base_force=force, base_moment=model.arm_hip[idx] * force, cache={})
    assert seven.roles.flexor_mask.sum() == 3
    m_j = spring_moments(seven, [0.0, 10.0, 60.0, 200.0, 450.0, 1000.0])
    got, want = _sweep_kernel.seed_kernel(seven, m_j), dense_seed_iteration(seven, m_j)
    assert got["iterations"] == want["iterations"]
    for key in ("force", "moment", "shortfall", "branch", "residual"):
        np.testing.assert_array_equal(got[key], want[key], err_msg=key)


_ONE_SIGNATURE_PROBE = """
import dataclasses
import numpy as np
from exotendon import (_curve_blocks, _fiber_jit, _jit_scalars, _qp_jit, _seed_jit, _so_final, _so_jit, _so_linear,
                       _sweep_jit, _sweep_kernel, redistribution)
from exotendon.spring import LinearTorsionalSpring
from tests.stored_calibration import stored_sweep_calibration
model = _sweep_kernel.sweep_model(stored_sweep_calibration())
def moments(k):
    return np.asarray(LinearTorsionalSpring().moment(model.hip, np.linspace(0.0, 1000.0, k)), dtype=float)
for k in (2, 101, 1001):  # one block, several blocks, a last block shorter than the others
    _sweep_kernel.seed_kernel(model, moments(k))
m_j = moments(12)
for knee in (False, True):  # the static optimization, hip only and hip + knee
    _sweep_kernel.static_optimization_kernel(model, m_j, knee_balance=knee, max_iterations=50, tolerance=1e-2)
# another caller's layouts: F-ordered arms and MTU lengths, a read-only spring moment
other = dataclasses.replace(model, arm_hip=np.asfortranarray(model.arm_hip), lmt=np.asfortranarray(model.lmt),
                            cache={})
m_j.flags.writeable = False
_sweep_kernel.seed_kernel(other, m_j)
_sweep_kernel.static_optimization_kernel(other, m_j, knee_balance=False, max_iterations=50, tolerance=1e-2)
# the public QP: writable, read-only and broadcast inputs, hip only and with the knee
rng = np.random.default_rng(0)
active, arm = rng.uniform(500.0, 1500.0, (6, 4)), np.array([0.02, 0.04, -0.05, -0.03])
frozen = active.copy()
frozen.flags.writeable = False
knee = redistribution.KneeBalance(np.array([0.0, 0.03, 0.0, -0.02]), np.linspace(-5.0, 5.0, 6))
for a, p, k in ((active, np.zeros((6, 4)), None), (frozen, np.zeros(4), None), (active, np.zeros(4), knee),
                (frozen, np.zeros((6, 4)), knee)):
    redistribution.static_optimization(a, p, arm, np.linspace(-20.0, 60.0, 6), knee=k)
base = np.array([[30.0], [10.0], [-5.0], [-15.0]])
redistribution.bounded_seed(base, np.array([90.0]), base - 5.0, base * 2.0, np.array([True, True, False, False]))
mods = (_curve_blocks, _fiber_jit, _jit_scalars, _qp_jit, _seed_jit, _so_final, _so_jit, _so_linear, _sweep_jit)
many = {f"{mod.__name__}.{name}": [str(s) for s in f.signatures] for mod in mods
        for name, f in vars(mod).items() if hasattr(f, "signatures") and len(f.signatures) > 1}
print(many)
"""


def test_every_compiled_stage_compiles_once_for_every_grid_mode_and_caller():
    """Regression (issue 13, cold run): a (4, ·) cell list passed as a column slice is C-contiguous
    only when the slice is the whole row, so the stages compiled a 'C' and an 'A' version, 6.4 s
    more of a cold ``exotendon run``. SeedWorkspace's lists are one column wider: one version.
    Likewise (issue 9) every compiled function of the sweep and of the QP compiles once whatever
    the caller's array flags: read-only or broadcast QP inputs, F-ordered model arrays, a
    read-only spring moment, the seed rule called by ``bounded_seed``, and module constants
    passed as arguments (typed ``Literal[int]``, one copy per value) were 15 extra versions, 2.4 MB
    of machine code, in a cold run of the suite. In a fresh process (the suite's other tests may
    call the stages with other layouts)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", _ONE_SIGNATURE_PROBE], cwd=root, capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": f"{root / 'src'}:{root}"})
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "{}", out.stdout


_JIT_MODULES = ("_curve_blocks", "_fiber_jit", "_jit_scalars", "_qp_jit", "_seed_jit", "_so_final", "_so_jit",
                "_so_linear", "_sweep_jit")


def test_no_compiled_call_passes_a_constant_argument():
    """Regression (issue 9): numba types a constant argument (``0``, ``True``, a module constant
    such as a scratch row ``_C``) as ``Literal[...]`` and compiles the callee once per value, a
    duplicate the probe above cannot see once the cache is warm (then the callees are not
    compiled at all): ``_qp_jit._one`` was compiled for rows (0, 2, 3, 4) and (13, 14, 15, 4),
    ``_two`` for ``True`` and for a bool. Inside every compiled function of the sweep's modules, a
    call of a compiled (not inlined) function passes no constant; ``np.int64(_C)`` is an int64.
    The one exception is deliberate: the unrolled seed rule's counts (one call, its own copy)."""
    import ast
    import importlib
    import inspect

    from numba.core.registry import CPUDispatcher

    def constant(node, mod):
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            node = node.operand
        if isinstance(node, ast.Constant):
            return isinstance(node.value, (bool, int, str))
        value = getattr(mod, node.id, None) if isinstance(node, ast.Name) else None
        return isinstance(value, (bool, int, str))

    found, calls = [], 0
    for name in _JIT_MODULES:
        mod = importlib.import_module(f"exotendon.{name}")
        for fn in ast.parse(inspect.getsource(mod)).body:
            if not (isinstance(fn, ast.FunctionDef) and isinstance(getattr(mod, fn.name, None), CPUDispatcher)):
                continue
            for call in ast.walk(fn):
                callee = getattr(mod, call.func.id, None) if isinstance(call, ast.Call) and isinstance(
                    call.func, ast.Name) else None
                if not (isinstance(callee, CPUDispatcher) and callee.targetoptions.get("inline") != "always"):
                    continue
                calls += 1
                if (name, fn.name, call.func.id) == ("_sweep_jit", "_seed_pass_unrolled", "_seed_rule"):
                    continue
                found += [f"{name}.{fn.name} line {call.lineno}: {call.func.id}(… {ast.unparse(a)} …)"
                          for a in list(call.args) + [k.value for k in call.keywords] if constant(a, mod)]
    assert calls > 20  # the scan sees the calls (qp_row → _two → _project, _boundary, _newton, …)
    assert found == []
