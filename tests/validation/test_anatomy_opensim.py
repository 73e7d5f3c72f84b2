"""The lumped muscles against OpenSim, on the two shared subjects' models (docs/anatomy.md).

Needs ``../shared/data`` (the ``shared_data`` fixture: skipped without it, a failure under
``EXOTENDON_REQUIRE_SHARED_DATA=1``) and the optional ``opensim`` package (skipped without it,
as in ``test_opensim.py``).

The reference is computed here with OpenSim directly, independently of
:mod:`exotendon.osim_anatomy`: the parts are named as in ``../shared/data/README.md``, each pose
is set with OpenSim's own assembly (``Coordinate.setValue(..., enforceConstraints=True)``, so
the Rajagopal patella follows the knee through its coupler constraint), and the moment arms are
OpenSim's ``computeMomentArm``. Bars (issue 10): lumped MTU length within 1 mm and moment arms
within 1.5 mm of the F_max-weighted values of the parts.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from exotendon.errors import ExotendonError, ParameterError
from exotendon.names import MUSCLES
from exotendon.paths import load_anatomy

LENGTH_BAR = 1.0e-3  # m
ARM_BAR = 1.5e-3  # m
DEG = math.pi / 180.0
REPO = Path(__file__).resolve().parents[2]

#: anatomy -> (model under ../shared/data, knee coordinate sign in flexion, parts per muscle)
MODELS = {
    "falisse2019_subject1": (
        "falisse2019_subject1/subject1.osim",
        -1.0,
        {
            "iliopsoas": ("iliacus_r", "psoas_r"),
            "rectus_femoris": ("rect_fem_r",),
            "gluteus_maximus": ("glut_max1_r", "glut_max2_r", "glut_max3_r"),
            "hamstrings": ("semimem_r", "semiten_r", "bifemlh_r"),
        },
    ),
    "rajagopal2016": (
        "rajagopal2016_walk/subject_walk_scaled.osim",
        1.0,
        {
            "iliopsoas": ("iliacus_r", "psoas_r"),
            "rectus_femoris": ("recfem_r",),
            "gluteus_maximus": ("glmax1_r", "glmax2_r", "glmax3_r"),
            "hamstrings": ("semimem_r", "semiten_r", "bflh_r"),
        },
    ),
}
POSES = [(h, k) for h in (-20.0, 0.0, 30.0) for k in (0.0, 60.0)]  # deg, flexion positive


@pytest.fixture(scope="module")
def osim():
    module = pytest.importorskip("opensim")
    module.Logger.removeFileSink()  # keep OpenSim from writing opensim.log into the checkout
    module.Logger.setLevelString("error")  # the Rajagopal model's meshes are not copied
    return module


@pytest.fixture(scope="module", params=sorted(MODELS))
def subject(request, osim, shared_data):
    name = request.param
    file, sign, parts = MODELS[name]
    return name, shared_data / file, sign, parts


@pytest.fixture(scope="module")
def reference(osim, subject):
    """:func:`_reference` at :data:`POSES` (read by three tests; computed once per subject, on a
    freshly opened model as before, so the same bits)."""
    name, path, sign, parts = subject
    return _reference(osim, path, sign, parts, POSES)


#: The dense grid of :func:`test_dense_grid_of_the_walking_range`: 3.2° x 4°, neither the fit grid
#: (2.5° x 5°) nor its cell centres.
DENSE_HIP, DENSE_KNEE = (a.ravel() for a in np.meshgrid(np.linspace(-35, 60, 31) * DEG, np.linspace(0, 100, 26) * DEG,
                                                         indexing="ij"))


def _take(samples, rows: slice):
    """The poses ``rows`` of an :class:`~exotendon.osim_anatomy.OsimPathSamples`."""
    from exotendon.osim_anatomy import OsimPathSamples

    tables = [{p: v[rows] for p, v in t.items()} for t in (samples.length, samples.hip_moment_arm, samples.knee_moment_arm)]
    return OsimPathSamples(samples.hip[rows], samples.knee[rows], samples.parts, samples.max_isometric_force, *tables)


@pytest.fixture(scope="module")
def sampled(osim, subject):
    """``sample_osim_paths(path, hip, knee, parts=..., knee_flexion_sign=...)`` (right side) at
    :data:`POSES`, then at the dense grid: one call (one opened model) per subject for the four
    tests that read the six poses and the dense grid's. The same bits as a call for each (each
    opens the model afresh; checked 2026-12-17, issue 9, on both subjects), and the parts and
    knee sign given are the ones found by default (:func:`test_moment_arms_and_lengths_at_the_six_poses`)."""
    from exotendon.osim_anatomy import sample_osim_paths

    name, path, sign, parts = subject
    hip, knee = (np.array(v) * DEG for v in zip(*POSES))
    return sample_osim_paths(path, np.concatenate([hip, DENSE_HIP]), np.concatenate([knee, DENSE_KNEE]), parts=parts,
                             knee_flexion_sign=sign)


@pytest.fixture(scope="module")
def samples(sampled):
    """The sampler at :data:`POSES` (read by four tests)."""
    return _take(sampled, slice(0, len(POSES)))


def _reference(osim, path, sign, parts, poses):
    """F_max-weighted length, hip and knee moment arm (flexion +) of each lumped muscle."""
    model = osim.Model(str(path))
    state = model.initSystem()
    hip = model.getCoordinateSet().get("hip_flexion_r")
    knee = model.getCoordinateSet().get("knee_angle_r")
    out = {m: np.zeros((3, len(poses))) for m in parts}
    for n, (h, k) in enumerate(poses):
        hip.setValue(state, h * DEG, False)
        knee.setValue(state, sign * k * DEG, True)  # assemble: coupled coordinates follow
        model.realizePosition(state)
        for lumped, names in parts.items():
            muscles = [model.getMuscles().get(p) for p in names]
            f = np.array([m.getMaxIsometricForce() for m in muscles])
            rows = [
                [m.getLength(state) for m in muscles],
                [m.getGeometryPath().computeMomentArm(state, hip) for m in muscles],
                [sign * m.getGeometryPath().computeMomentArm(state, knee) for m in muscles],
            ]
            out[lumped][:, n] = np.array(rows) @ (f / f.sum())
    return out


def test_moment_arms_and_lengths_at_the_six_poses(osim, subject, reference):
    name, path, sign, parts = subject
    anatomy = load_anatomy(name)
    ref = reference
    hip, knee = (np.array(v) * DEG for v in zip(*POSES))
    lengths = anatomy.paths.length(hip, knee)
    arm_hip, arm_knee = anatomy.paths.moment_arms(hip, knee)
    for m, muscle in enumerate(MUSCLES):
        assert anatomy.muscle(muscle).parts == parts[muscle]
        L, r_h, r_k = ref[muscle]
        np.testing.assert_array_less(np.abs(lengths[m] - L), LENGTH_BAR, err_msg=f"{name} {muscle} length")
        np.testing.assert_array_less(np.abs(arm_hip[m] - r_h), ARM_BAR, err_msg=f"{name} {muscle} hip arm")
        np.testing.assert_array_less(np.abs(arm_knee[m] - r_k), ARM_BAR, err_msg=f"{name} {muscle} knee arm")


def test_fast_sampler_equals_opensim_assembly(osim, subject, reference, samples):
    """osim_anatomy sets coupled coordinates itself (fast); it must equal OpenSim's assembly.

    To 1 µm / 1 µm: OpenSim's assembler meets the Rajagopal patella coupler only to its own
    accuracy (0.5 µm in the rectus femoris length), far inside the 1 mm bar.
    """
    ref = reference
    for muscle in MUSCLES:
        for mine, theirs in zip(samples.lumped(muscle), ref[muscle]):
            np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-6)


def test_muscles_that_do_not_cross_the_knee_have_exactly_zero_knee_moment_arms(osim, subject, reference, samples):
    """The sampler does not ask OpenSim for the knee moment arm of a part whose path cannot
    reach the knee (osim_anatomy, ``_knee_free_parts``: every point and wrap object on the pelvis
    or femur side of the knee and patella joints): it writes 0. OpenSim's own computeMomentArm
    is exactly 0 there too (the reference here asks it), and the knee-crossing muscles are
    asked and are not 0."""
    name, path, sign, parts = subject
    ref = reference
    for muscle in ("iliopsoas", "gluteus_maximus"):
        assert np.all(ref[muscle][2] == 0.0), (name, muscle, ref[muscle][2])
        for part in parts[muscle]:
            assert np.all(samples.knee_moment_arm[part] == 0.0), (name, part)
    for muscle in ("rectus_femoris", "hamstrings"):
        assert np.all(np.abs(ref[muscle][2]) > 1e-3), (name, muscle)
        np.testing.assert_allclose(samples.lumped(muscle)[2], ref[muscle][2], rtol=0, atol=1e-6)


def test_sampled_moment_arms_are_opensims_bit_for_bit(osim, subject, samples):
    """The sampler asks OpenSim's computeMomentArm only where it must (osim_anatomy: a moment
    arm about a coordinate no constraint names is read as one entry of J^T F of a unit tension;
    a part that cannot reach the knee gets 0). At the sampler's own poses (hip and knee set, the
    knee's couplers from their functions, no assembly) every part's moment arms are OpenSim's
    computeMomentArm, bit for bit."""
    name, path, sign, parts = subject
    model = osim.Model(str(path))
    cs, constraints = model.getCoordinateSet(), model.getConstraintSet()
    hip, knee = cs.get("hip_flexion_r"), cs.get("knee_angle_r")
    couplers = []
    for i in range(constraints.getSize()):
        c = osim.CoordinateCouplerConstraint.safeDownCast(constraints.get(i))
        if c is not None and c.getIndependentCoordinateNames().get(0) == "knee_angle_r":
            couplers.append((cs.get(c.getDependentCoordinateName()), c.getFunction()))
    for coordinate in (hip, knee, *(dep for dep, _ in couplers)):
        coordinate.set_clamped(False)
    state = model.initSystem()
    bits = lambda x: np.float64(x).tobytes()  # noqa: E731
    for n, (h, k) in enumerate(POSES):
        hip.setValue(state, h * DEG, False)
        knee.setValue(state, sign * k * DEG, False)
        for dep, fn in couplers:
            dep.setValue(state, fn.calcValue(osim.Vector(1, sign * k * DEG)), False)
        model.realizePosition(state)
        for part in (p for ps in parts.values() for p in ps):
            geometry = model.getMuscles().get(part).getGeometryPath()
            assert bits(samples.hip_moment_arm[part][n]) == bits(geometry.computeMomentArm(state, hip)), (name, part, h, k)
            assert bits(samples.knee_moment_arm[part][n]) == bits(sign * geometry.computeMomentArm(state, knee)), (
                name, part, h, k)


def test_dense_grid_of_the_walking_range(osim, subject, sampled):
    name, path, sign, parts = subject
    anatomy = load_anatomy(name)
    hip, knee = DENSE_HIP, DENSE_KNEE
    samples = _take(sampled, slice(len(POSES), None))  # sample_osim_paths(path, hip, knee, parts=parts, knee_flexion_sign=sign)
    assert np.array_equal(samples.hip, hip) and np.array_equal(samples.knee, knee)
    for muscle in MUSCLES:
        p = anatomy.muscle(muscle).path
        inside = p.in_range(hip, knee)
        assert inside.mean() > 0.75, f"{name} {muscle}: fitted range covers {inside.mean():.0%}"
        L, r_h, r_k = (v[inside] for v in samples.lumped(muscle))
        a_h, a_k = p.moment_arms(hip[inside], knee[inside])
        assert np.max(np.abs(p.length(hip[inside], knee[inside]) - L)) < LENGTH_BAR, muscle
        assert np.max(np.abs(a_h - r_h)) < ARM_BAR, muscle
        assert np.max(np.abs(a_k - r_k)) < ARM_BAR, muscle
    # the fitted ranges hold walking: hip -15..+30°, knee 0..75° of flexion
    for m in anatomy.muscles:
        assert m.path.hip_range[0] <= -15 * DEG and m.path.hip_range[1] >= 30 * DEG
        assert m.path.knee_range[0] <= 0.0 and m.path.knee_range[1] >= 75 * DEG


def _script():
    spec = importlib.util.spec_from_file_location("make_muscle_paths", REPO / "scripts" / "make_muscle_paths.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_shipped_files_are_what_the_script_makes(osim, subject, shared_data):
    name = subject[0]
    script = _script()
    built = script.build(name, shared_data)
    shipped = load_anatomy(name)
    # parameters, parts, orders, ranges and metadata equal; numbers within float tolerance
    assert script.differences(shipped, built, rtol=1e-6, atol=1e-9) == []
    h, k = np.meshgrid(np.linspace(-30, 60, 19) * DEG, np.linspace(0, 80, 9) * DEG)
    np.testing.assert_allclose(built.paths.length(h, k), shipped.paths.length(h, k), rtol=0, atol=1e-9)
    for a, b in zip(built.paths.moment_arms(h, k), shipped.paths.moment_arms(h, k)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


# --- clear errors --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def falisse_text(shared_data):
    return (shared_data / MODELS["falisse2019_subject1"][0]).read_text(encoding="utf-8")


def test_missing_muscle_is_a_one_line_error(osim, falisse_text, tmp_path):
    from exotendon.osim_anatomy import muscles_from_osim

    f = tmp_path / "no_psoas.osim"
    f.write_text(falisse_text.replace('name="psoas_r"', 'name="zzz_r"'), encoding="utf-8")
    with pytest.raises(ExotendonError, match=r"no_psoas\.osim: no iliopsoas part matching 'psoas'") as e:
        muscles_from_osim(f)
    assert "\n" not in str(e.value)


def test_missing_coordinate_and_bad_options(osim, shared_data, tmp_path):
    from exotendon.osim_anatomy import muscles_from_osim

    path = shared_data / MODELS["rajagopal2016"][0]
    with pytest.raises(ExotendonError, match=r"subject_walk_scaled\.osim: no knee coordinate 'knee_r'"):
        muscles_from_osim(path, coordinates={"knee": "knee_r"})
    with pytest.raises(ExotendonError, match="no such OpenSim model file"):
        muscles_from_osim(tmp_path / "absent.osim")
    with pytest.raises(ParameterError, match="side"):
        muscles_from_osim(path, side="x")
    with pytest.raises(ParameterError, match="knee_flexion_sign"):
        muscles_from_osim(path, knee_flexion_sign=2)
    with pytest.raises(ExotendonError, match="rectus_femoris: no muscle named nope_r"):
        muscles_from_osim(path, parts={"rectus_femoris": ["nope_r"]})
    # the wrong knee sign is caught by the hamstrings' path
    with pytest.raises(ExotendonError, match="wrong knee convention"):
        muscles_from_osim(path, knee_flexion_sign=-1)


def test_degrootefregly_muscles_read_the_same(osim, shared_data, tmp_path):
    """DeGrooteFregly2016Muscle keeps the parameters where Thelen2003Muscle does.

    Only the lumped muscles' parts are converted and kept (the model's other muscles are removed
    first): what is read here, the parts' classes, parameters and path fits, is the same, bit for
    bit, as with all 92 muscles converted (checked 2026-12-17, issue 9: the anatomy's to_dict
    equal but for the file's sha256), and OpenSim's replaceMuscles of the other 83 was ~70 % of
    this test's CPU."""
    from exotendon.osim_anatomy import muscles_from_osim
    from exotendon.path_fit import PathFit

    file, _, parts = MODELS["falisse2019_subject1"]
    model = osim.Model(str(shared_data / file))
    keep = {p for names in parts.values() for p in names}
    forces = model.updForceSet()
    for i in reversed(range(forces.getSize())):
        if osim.Muscle.safeDownCast(forces.get(i)) is not None and forces.get(i).getName() not in keep:
            forces.remove(i)
    osim.DeGrooteFregly2016Muscle.replaceMuscles(model)
    model.finalizeConnections()
    f = tmp_path / "degroote.osim"
    model.printToXML(str(f))
    coarse = PathFit(hip_step=10 * DEG, knee_step=20 * DEG, max_order=3)
    with pytest.warns(UserWarning, match="no polynomial up to order 3 meets"):
        anatomy = muscles_from_osim(f, fit=coarse)
    shipped = load_anatomy("falisse2019_subject1")
    for a, b in zip(anatomy.muscles, shipped.muscles):
        assert set(a.part_classes) == {"DeGrooteFregly2016Muscle"}
        assert a.parts == b.parts
        for field in ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
                      "pennation_angle", "max_contraction_velocity"):
            assert getattr(a, field) == pytest.approx(getattr(b, field), rel=1e-12), (a.name, field)
    fits = anatomy.metadata["fit"]["muscles"].values()
    assert not all(f["meets_error_bars"] for f in fits), "the warning names a muscle that misses"


def test_left_side_mirrors_the_right(osim, subject, samples):
    """side="l" finds the _l muscles and coordinates; both shared models are symmetric."""
    from exotendon.osim_anatomy import sample_osim_paths

    name, path, sign, parts = subject
    hip, knee = (np.array(v) * DEG for v in zip(*POSES))
    right = samples  # sample_osim_paths(path, hip, knee, side="r"): "r" is the default side
    left = sample_osim_paths(path, hip, knee, side="l")
    for muscle in MUSCLES:
        assert left.parts[muscle] == tuple(p[:-2] + "_l" for p in parts[muscle])
        for a, b in zip(left.lumped(muscle), right.lumped(muscle)):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-6)
