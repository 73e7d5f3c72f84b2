"""Lumped hip muscles from a subject's OpenSim model: parameters and fitted path polynomials.

Needs the optional ``opensim`` package (``pip install exotendon[opensim]``), imported only
inside the functions. :func:`muscles_from_osim` reads a model and returns an
:class:`exotendon.paths.Anatomy`; the rest of exotendon uses that object (or the shipped
files, :func:`exotendon.paths.load_anatomy`) and never imports opensim.

What it does (``docs/anatomy.md`` has the reasons):

- **Parts.** Each lumped muscle is found by name among the model's muscles of one side:
  iliopsoas = iliacus + psoas; rectus femoris; gluteus maximus = all its bundles; hamstrings =
  semimembranosus + semitendinosus + biceps femoris long head (:data:`LUMPING`).
- **Parameters** from the properties every OpenSim ``Muscle`` class stores (Thelen2003Muscle,
  Millard2012EquilibriumMuscle, DeGrooteFregly2016Muscle, ...): F_max summed; l0, tendon
  slack, pennation at l0 and V_max F_max-weighted means.
- **Paths.** OpenSim's own path lengths (``GeometryPath.getLength``) and moment arms
  (``computeMomentArm``) are sampled over the walking range, hip −35…+60° and knee 0…100° of
  flexion, the other coordinates at their defaults; the F_max-weighted means of the parts are
  fitted by a polynomial whose order is the smallest that meets the error bar
  (:class:`exotendon.path_fit.PathFit`).
- **Knee convention.** Internally the knee is positive in flexion. gait2392-family models
  (knee range about −120…+10°) are negative in flexion; Rajagopal-family walker knees
  (0…+140°) positive. The sign is taken from the coordinate's range and checked against the
  hamstrings' path (a knee flexor shortens in flexion).

Examples
--------
>>> LUMPING["hamstrings"]
('semimem', 'semiten', 'bifemlh|bflh|bf_lh|biceps_femoris_lh')
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ExotendonError, ParameterError
from .path_fit import LENGTH_TOLERANCE, MOMENT_ARM_TOLERANCE, PathFit, fit_path
from .paths import Anatomy, LumpedMuscle

__all__ = ["LUMPING", "KNOWN_MUSCLE_CLASSES", "OsimPathSamples", "muscles_from_osim", "sample_osim_paths"]

#: Lumped muscle -> regular expressions (full match on the muscle name without its ``_r`` /
#: ``_l`` suffix), one per part; every part must match at least one muscle, and every muscle
#: it matches is lumped (so all gluteus maximus bundles are). Names of gait2392 / Delp 1990
#: (``rect_fem``, ``glut_max1``, ``bifemlh``) and Rajagopal 2016 (``recfem``, ``glmax1``,
#: ``bflh``) models.
LUMPING: dict[str, tuple[str, ...]] = {
    "iliopsoas": ("iliacus", "psoas"),
    "rectus_femoris": ("rect_fem|recfem|rectus_femoris",),
    "gluteus_maximus": (r"(glut_max|glmax|gmax|gluteus_maximus)\d*",),
    "hamstrings": ("semimem", "semiten", "bifemlh|bflh|bf_lh|biceps_femoris_lh"),
}

#: Muscle classes checked against the two shared models and the OpenSim documentation: all
#: keep F_max, l0, tendon slack, pennation at l0 and V_max [l0/s] in the base-class
#: properties of ``OpenSim::Muscle``. Other Muscle classes are read the same way.
KNOWN_MUSCLE_CLASSES = (
    "Thelen2003Muscle",
    "Millard2012EquilibriumMuscle",
    "Millard2012AccelerationMuscle",
    "DeGrooteFregly2016Muscle",
)

_DEG = math.pi / 180.0


@dataclasses.dataclass(frozen=True)
class OsimPathSamples:
    """OpenSim's path lengths and moment arms of the parts, sampled at poses.

    Parameters
    ----------
    hip, knee : numpy.ndarray
        Poses (N,) [rad], project convention (flexion positive).
    parts : dict
        Lumped muscle -> tuple of OpenSim muscle names.
    max_isometric_force : dict
        OpenSim muscle -> F_max [N].
    length, hip_moment_arm, knee_moment_arm : dict
        OpenSim muscle -> (N,) [m]; moment arms −∂L/∂q in the project convention.
    """

    hip: np.ndarray
    knee: np.ndarray
    parts: dict
    max_isometric_force: dict
    length: dict
    hip_moment_arm: dict
    knee_moment_arm: dict

    def weights(self, muscle: str) -> np.ndarray:
        """F_max shares of the parts of ``muscle`` (sum 1)."""
        f = np.array([self.max_isometric_force[p] for p in self.parts[muscle]])
        return f / f.sum()

    def lumped(self, muscle: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """F_max-weighted length, hip and knee moment arm of ``muscle`` [m], each (N,)."""
        w = self.weights(muscle)
        return tuple(
            w @ np.array([table[p] for p in self.parts[muscle]])
            for table in (self.length, self.hip_moment_arm, self.knee_moment_arm)
        )


def _opensim():
    try:
        import opensim
    except ImportError as exc:
        raise ImportError(
            "reading an OpenSim model needs the optional 'opensim' package: "
            "pip install 'exotendon[opensim]' (or use the shipped anatomies, "
            "exotendon.paths.load_anatomy)"
        ) from exc
    return opensim


def _fail(path: Path, what: str) -> ExotendonError:
    return ExotendonError(f"{path}: {what}")


class _Model:
    """An OpenSim model opened for sampling the paths of its hip muscles (internal)."""

    def __init__(self, path, side, parts, coordinates, knee_flexion_sign):
        osim = _opensim()
        self.osim, self.path = osim, Path(path)
        if not self.path.is_file():
            raise _fail(self.path, "no such OpenSim model file")
        if side not in ("r", "l"):
            raise ParameterError(f"side = {side!r}; expected 'r' or 'l'")
        level = osim.Logger.getLevelString()
        osim.Logger.setLevelString("error")  # missing mesh files are not our business
        try:
            self.model = osim.Model(str(self.path))
        except Exception as exc:  # OpenSim raises RuntimeError subclasses
            raise _fail(self.path, f"OpenSim cannot read the model ({exc})") from None
        finally:
            osim.Logger.setLevelString(level)
        names = [n for n in (coordinates or {}) if n not in ("hip", "knee")]
        if names:
            raise ParameterError(f"coordinates has keys {names}; expected 'hip' and/or 'knee'")
        coords = {"hip": f"hip_flexion_{side}", "knee": f"knee_angle_{side}", **(coordinates or {})}
        cset = self.model.getCoordinateSet()
        for role, name in coords.items():
            if not cset.contains(name):
                raise _fail(self.path, f"no {role} coordinate {name!r} (pass coordinates={{'{role}': ...}})")
        self.coordinate_names = coords
        self.parts = self._find_parts(side, parts)
        self.knee_sign = self._knee_sign(cset.get(coords["knee"]), knee_flexion_sign)
        # unclamp, so the walking range is reachable in models whose range is narrower
        coupled = self._couplers(cset)
        for name in (coords["hip"], coords["knee"], *(dep for dep, _ in coupled)):
            cset.get(name).set_clamped(False)
        self.state = self.model.initSystem()
        self.hip, self.knee = cset.get(coords["hip"]), cset.get(coords["knee"])
        self.coupled = [(cset.get(dep), fn) for dep, fn in coupled]
        self.assemble = self._needs_assembly()
        self.muscles = {p: self.model.getMuscles().get(p) for ps in self.parts.values() for p in ps}
        self.knee_free = self._knee_free_parts()
        self.unit_slots = self._unit_coupling_slots()
        self._check_signs()

    # -- set-up ----------------------------------------------------------------------------
    def _find_parts(self, side, parts) -> dict[str, tuple[str, ...]]:
        ms = self.model.getMuscles()
        available = [ms.get(i).getName() for i in range(ms.getSize())]
        suffix = f"_{side}"
        found: dict[str, tuple[str, ...]] = {}
        for muscle, patterns in LUMPING.items():
            if parts and muscle in parts:
                names = tuple(parts[muscle])
                missing = [n for n in names if n not in available]
                if not names or missing:
                    raise _fail(self.path, f"{muscle}: no muscle named {', '.join(missing) or '(none given)'}")
                found[muscle] = names
                continue
            names = []
            for pattern in patterns:
                hits = [n for n in available if n.endswith(suffix) and re.fullmatch(pattern, n[: -len(suffix)])]
                if not hits:
                    raise _fail(
                        self.path,
                        f"no {muscle} part matching {pattern!r}{suffix} among the {len(available)} "
                        f"muscles (name it: parts={{'{muscle}': [...]}})",
                    )
                names += sorted(hits)
            found[muscle] = tuple(names)
        unknown = sorted(set(parts or {}) - set(LUMPING))
        if unknown:
            raise ParameterError(f"parts has unknown muscles {unknown}; expected {list(LUMPING)}")
        return found

    def _knee_sign(self, coord, given) -> float:
        if given is not None:
            if given not in (1, -1):
                raise ParameterError(f"knee_flexion_sign = {given!r}; expected +1, -1 or None")
            return float(given)
        lo, hi = coord.getRangeMin(), coord.getRangeMax()
        if hi <= 30 * _DEG and lo <= -60 * _DEG:
            return -1.0  # gait2392 family: flexion negative
        if lo >= -30 * _DEG and hi >= 60 * _DEG:
            return 1.0  # walker knee (Rajagopal family): flexion positive
        raise _fail(
            self.path,
            f"cannot tell the knee convention of {coord.getName()!r} from its range "
            f"{math.degrees(lo):.0f}…{math.degrees(hi):.0f}°; pass knee_flexion_sign=+1 or -1",
        )

    def _couplers(self, cset) -> list[tuple[str, Any]]:
        """(dependent coordinate, function) of the couplers driven by the knee alone."""
        out = []
        cons = self.model.getConstraintSet()
        for i in range(cons.getSize()):
            c = self.osim.CoordinateCouplerConstraint.safeDownCast(cons.get(i))
            if c is None or not cons.get(i).get_isEnforced():
                continue
            ind = c.getIndependentCoordinateNames()
            if ind.getSize() == 1 and ind.get(0) == self.coordinate_names["knee"]:
                out.append((c.getDependentCoordinateName(), c.getFunction()))
        return out

    def _needs_assembly(self) -> bool:
        """Whether constraints other than the knee couplers need OpenSim's assembler.

        A coordinate coupler that involves neither the hip nor the knee coordinate (e.g. the
        other leg's patellofemoral coupler) is satisfied by ``initSystem`` and stays so while
        only the hip and knee move, so it needs no assembly; any other enforced constraint does.
        """
        sampled = set(self.coordinate_names.values()) | {dep.getName() for dep, _ in self.coupled}
        cons = self.model.getConstraintSet()
        others = 0
        for i in range(cons.getSize()):
            c = cons.get(i)
            if not c.get_isEnforced():
                continue
            cc = self.osim.CoordinateCouplerConstraint.safeDownCast(c)
            if cc is not None:
                ind = cc.getIndependentCoordinateNames()
                names = {ind.get(j) for j in range(ind.getSize())} | {cc.getDependentCoordinateName()}
                if names & sampled:
                    others += 1  # a knee coupler (counted below) or one driven by the hip/knee
                continue
            others += 1
        return others > len(self.coupled)

    def _knee_free_parts(self) -> frozenset[str]:
        """Parts whose knee moment arm is 0 by the model's structure: every path point and wrap
        object on a body outside the subtrees below the knee's and its couplers' joints, no
        ``MovingPathPoint``, no ``ConditionalPathPoint`` on those coordinates, no assembly. J^T F
        of a unit tension (``MomentArmSolver``) is then exactly 0 there: :meth:`sample` writes 0
        instead of asking OpenSim (bit for bit the same on both shared models, issue 9)."""
        if self.assemble:
            return frozenset()
        osim, joints, children = self.osim, self.model.getJointSet(), {}
        for j in (joints.get(i) for i in range(joints.getSize())):
            children.setdefault(j.getParentFrame().findBaseFrame().getName(), []).append(j.getChildFrame().findBaseFrame().getName())
        knee_like = [self.knee, *(dep for dep, _ in self.coupled)]
        below, stack = set(), [c.getJoint().getChildFrame().findBaseFrame().getName() for c in knee_like]
        while stack:
            body = stack.pop()
            if body not in below:
                below.add(body)
                stack += children.get(body, [])
        knee_names, free = {c.getName() for c in knee_like}, set()
        for name, muscle in self.muscles.items():
            path = osim.GeometryPath.safeDownCast(muscle.getPath())
            if path is None:  # not a point-based path: ask OpenSim
                continue
            points, wraps = path.getPathPointSet(), path.getWrapSet()
            pts = [points.get(i) for i in range(points.getSize())]
            bodies = {p.getParentFrame().findBaseFrame().getName() for p in pts}
            bodies |= {wraps.get(i).getWrapObject().getFrame().findBaseFrame().getName() for i in range(wraps.getSize())}
            moving = any(osim.MovingPathPoint.safeDownCast(p) is not None for p in pts)
            conditional = {c.getSocket("coordinate").getConnecteePath().rsplit("/", 1)[-1] for c in
                           (osim.ConditionalPathPoint.safeDownCast(p) for p in pts) if c is not None}
            if not (bodies & below) and not moving and not (conditional & knee_names):
                free.add(name)
        return frozenset(free)

    def _unit_coupling_slots(self) -> dict[str, tuple[int, tuple[int, ...]]]:
        """joint -> (slot in u of the hip / knee coordinate, slots of the other coordinates constraints
        name): :meth:`_moment_arm` reads the moment arm as one entry of g = J^T F (+ the path's mobility
        forces). ``MomentArmSolver`` dots g with the coupling vector (the speeds that satisfy the
        constraints when only this coordinate moves: a state copy realized to Velocity and projected,
        the cost of each call). With only couplers enforced it is the slot's unit vector for a
        coordinate no constraint names; for one a coupler names (Rajagopal's knee, which the patella
        follows) 1 at the slot and 0 outside the named coordinates: where g is exactly 0 at the other
        named slots (the hamstrings do not pull on the patella) the moment arm is g at the slot, else
        OpenSim is asked (rectus femoris). Checked bit for bit against ``computeMomentArm`` at four poses
        for every part, else that joint asks OpenSim (issue 9: hip and knee on both shared models)."""
        cons, named = self.model.getConstraintSet(), set()
        for i in range(cons.getSize()):
            if not cons.get(i).get_isEnforced():
                continue
            cc = self.osim.CoordinateCouplerConstraint.safeDownCast(cons.get(i))
            if cc is None:
                return {}
            ind = cc.getIndependentCoordinateNames()
            named |= {ind.get(j) for j in range(ind.getSize())} | {cc.getDependentCoordinateName()}
        self._matter, slots, nu, zero = self.model.getMatterSubsystem(), {}, self.state.getNU(), self.osim.Vec3(0.0)
        # zero forces that _moment_arm copies at every call (a copy costs a third of new vectors)
        self._no_forces = self.osim.VectorOfSpatialVec(self.model.getBodySet().getSize() + 1, self.osim.SpatialVec(zero, zero))
        self._no_mobility, self._generalized = self.osim.Vector(nu, 0.0), self.osim.Vector(nu, 0.0)
        cset, unit = self.model.getCoordinateSet(), {}
        for name in {self.hip.getName(), self.knee.getName(), *named}:
            self.state.updU().setToZero()
            cset.get(name).setSpeedValue(self.state, 1.0)
            u = self.state.getU().to_numpy()
            self.state.updU().setToZero()
            unit[name] = int(np.argmax(u)) if np.count_nonzero(u) == 1 and u.max() == 1.0 else None
        for joint, coordinate in (("hip", self.hip), ("knee", self.knee)):
            name = coordinate.getName()
            others = tuple(unit[n] for n in sorted(named - {name}))
            if unit[name] is not None and (name not in named or None not in others):  # (hip: unit vector)
                slots[joint] = (unit[name], others if name in named else ())
        bits = lambda x: np.float64(x).tobytes()  # noqa: E731
        for joint in list(slots):
            coordinate = self.hip if joint == "hip" else self.knee
            for h, k in ((0.0, 0.0), (30 * _DEG, 0.0), (20 * _DEG, 60 * _DEG), (-20 * _DEG, 90 * _DEG)):
                self._pose(h, k)
                try:
                    same = all(bits(self._moment_arm(m.getGeometryPath(), (joint,), slots)[0])
                               == bits(m.getGeometryPath().computeMomentArm(self.state, coordinate))
                               for m in self.muscles.values())
                except RuntimeError:  # e.g. a body count that is not the mobilized bodies'
                    same = False
                if not same:
                    slots.pop(joint)
                    break
        return slots

    def _moment_arm(self, path, joints: tuple, slots: dict | None = None) -> list[float]:
        """``computeMomentArm`` of ``path`` about each of ``joints`` ("hip", "knee"; model sign; state at Position)."""
        slots, out, mobility = self.unit_slots if slots is None else slots, [], None
        for joint in joints:
            coordinate = self.hip if joint == "hip" else self.knee
            if joint in slots and mobility is None:
                forces, mobility = self.osim.VectorOfSpatialVec(self._no_forces), self.osim.Vector(self._no_mobility)
                path.addInEquivalentForces(self.state, 1.0, forces, mobility)  # (into the zero copies)
                self._matter.multiplyBySystemJacobianTranspose(self.state, forces, self._generalized)  # (overwrites it)
            slot, others = slots.get(joint, (None, ()))
            if slot is None or any(self._generalized.get(j) + mobility.get(j) != 0.0 for j in others):
                out.append(path.computeMomentArm(self.state, coordinate))  # (or the path pulls on a coupled coordinate)
            else:  # (the dot product's sum starts at +0)
                out.append(0.0 + (self._generalized.get(slot) + mobility.get(slot)))
        return out

    def _check_signs(self) -> None:
        hip_ = self._lengths(np.array([0.0, 30 * _DEG]), np.zeros(2))
        knee_ = self._lengths(np.full(2, 20 * _DEG), np.array([0.0, 60 * _DEG]))
        ilio = self.parts["iliopsoas"][0]
        if not hip_[ilio][1] < hip_[ilio][0]:
            raise _fail(self.path, f"{ilio} does not shorten in hip flexion: is "
                        f"{self.coordinate_names['hip']!r} positive in flexion?")
        ham = self.parts["hamstrings"][0]
        if not knee_[ham][1] < knee_[ham][0]:
            raise _fail(self.path, f"{ham} does not shorten in knee flexion with knee_flexion_sign "
                        f"{self.knee_sign:+.0f}: wrong knee convention")

    # -- sampling --------------------------------------------------------------------------
    def _pose(self, hip: float, knee: float) -> None:
        q = self.knee_sign * knee
        self.hip.setValue(self.state, hip, False)
        self.knee.setValue(self.state, q, self.assemble and not self.coupled)
        for dep, fn in self.coupled:
            dep.setValue(self.state, fn.calcValue(self.osim.Vector(1, q)), self.assemble)
        self.model.realizePosition(self.state)

    def _lengths(self, hip, knee) -> dict[str, np.ndarray]:
        out = {p: np.empty(hip.size) for p in self.muscles}
        for n, (h, k) in enumerate(zip(hip, knee)):
            self._pose(float(h), float(k))
            for p, m in self.muscles.items():
                out[p][n] = m.getLength(self.state)
        return out

    def sample(self, hip, knee) -> OsimPathSamples:
        hip, knee = (np.asarray(a, float).ravel() for a in np.broadcast_arrays(hip, knee))
        tables = {w: {p: np.empty(hip.size) for p in self.muscles} for w in ("L", "h", "k")}
        for n, (h, k) in enumerate(zip(hip, knee)):
            self._pose(float(h), float(k))
            for p, m in self.muscles.items():
                path = m.getGeometryPath()
                tables["L"][p][n] = m.getLength(self.state)
                arms = self._moment_arm(path, ("hip",) if p in self.knee_free else ("hip", "knee"))
                tables["h"][p][n], tables["k"][p][n] = arms[0], self.knee_sign * (arms[1] if len(arms) > 1 else 0.0)
        fmax = {p: m.getMaxIsometricForce() for p, m in self.muscles.items()}
        return OsimPathSamples(hip, knee, dict(self.parts), fmax, tables["L"], tables["h"], tables["k"])

    def coordinate_range(self, joint: str) -> tuple[float, float]:
        """The model's range of the hip or knee coordinate [rad, project convention]."""
        c = self.hip if joint == "hip" else self.knee
        sign = self.knee_sign if joint == "knee" else 1.0
        ends = sorted(sign * v for v in (c.getRangeMin(), c.getRangeMax()))
        return ends[0], ends[1]

    def switches(self, muscle: str) -> list[tuple[str, str, float]]:
        """(point, joint, angle [rad, project convention]) of the parts' conditional path points.

        A ``ConditionalPathPoint`` is part of the path only while its coordinate is inside its
        range, so the path length may jump where it switches.
        """
        out = []
        for part in self.parts[muscle]:
            points = self.muscles[part].getGeometryPath().getPathPointSet()
            for i in range(points.getSize()):
                cp = self.osim.ConditionalPathPoint.safeDownCast(points.get(i))
                if cp is None:
                    continue
                coordinate = cp.getSocket("coordinate").getConnecteePath().rsplit("/", 1)[-1]
                for joint, name in self.coordinate_names.items():
                    if coordinate == name:
                        sign = self.knee_sign if joint == "knee" else 1.0
                        out += [(cp.getName(), joint, sign * cp.get_range(e)) for e in (0, 1)]
        return out

    def parameters(self, muscle: str) -> dict:
        names = self.parts[muscle]
        ms = [self.muscles[p] for p in names]
        f = np.array([m.getMaxIsometricForce() for m in ms])
        if not np.all(f > 0):
            raise _fail(self.path, f"{muscle}: a part has F_max ≤ 0 ({dict(zip(names, f))})")
        w = f / f.sum()
        return {
            "max_isometric_force": float(f.sum()),
            "optimal_fiber_length": float(w @ [m.getOptimalFiberLength() for m in ms]),
            "tendon_slack_length": float(w @ [m.getTendonSlackLength() for m in ms]),
            "pennation_angle": float(w @ [m.getPennationAngleAtOptimalFiberLength() for m in ms]),
            "max_contraction_velocity": float(w @ [m.getMaxContractionVelocity() for m in ms]),
            "parts": names,
            "part_classes": tuple(m.getConcreteClassName() for m in ms),
            "weights": tuple(float(v) for v in w),
        }

    def body_mass(self) -> float:
        bodies = self.model.getBodySet()
        return float(sum(bodies.get(i).getMass() for i in range(bodies.getSize())))


def sample_osim_paths(path, hip, knee, side: str = "r", *, parts=None, coordinates=None,
                      knee_flexion_sign=None) -> OsimPathSamples:
    """Sample OpenSim's path lengths and moment arms of the lumped muscles' parts.

    Parameters
    ----------
    path : str or Path
        ``.osim`` file.
    hip, knee : array_like
        Poses [rad], hip and knee positive in flexion (broadcast together, then flattened).
    side : {"r", "l"}
    parts : dict, optional
        Lumped muscle -> OpenSim muscle names, overriding :data:`LUMPING` for that muscle.
    coordinates : dict, optional
        ``{"hip": name, "knee": name}`` (default ``hip_flexion_<side>``, ``knee_angle_<side>``).
    knee_flexion_sign : {+1, -1}, optional
        Sign of the model's knee coordinate in flexion (default: from its range).

    Returns
    -------
    OsimPathSamples
        Lengths and moment arms (−∂L/∂q, project convention) per part; ``lumped(name)`` gives
        the F_max-weighted values. The other coordinates stay at their defaults; coordinates
        coupled to the knee follow it.
    """
    model = _Model(path, side, parts, coordinates, knee_flexion_sign)
    return model.sample(hip, knee)


def _inside(hip, knee, ranges) -> np.ndarray:
    (h0, h1), (k0, k1) = ranges
    tol = 1e-12
    return (hip >= h0 - tol) & (hip <= h1 + tol) & (knee >= k0 - tol) & (knee <= k1 + tol)


def _ranges(model: _Model, muscle: str, fit: PathFit):
    """The muscle's fit ranges [rad] and why they are narrower than the walking range.

    - Inside the model's own coordinate ranges only (outside them a model's wrapping surfaces
      need not hold: e.g. Rajagopal 2016's psoas leaves its wrap cylinder below −30° of hip
      flexion, the lower end of ``hip_flexion_r``'s range, and its length jumps by 9 mm).
    - Cut where a conditional path point inside the range makes the lumped length jump by more
      than ``fit.margin`` × the length bar or a moment arm by more than ``fit.margin`` × the
      moment-arm bar (gait2392's ``rect_fem_r-P2`` at 83.65° of knee flexion, its
      ``iliacus_r-P3`` at 45° of hip flexion); the side kept holds the neutral posture (0 rad).
    """
    ranges, limits = {}, []
    for joint, walking in (("hip", fit.hip_range), ("knee", fit.knee_range)):
        lo, hi = model.coordinate_range(joint)
        ranges[joint] = [max(walking[0], lo), min(walking[1], hi)]
        if ranges[joint] != list(walking):
            limits.append({"joint": joint, "reason": "model coordinate range",
                           "range": [lo, hi]})
    step = 0.01 * _DEG
    for point, joint, angle in model.switches(muscle):
        lo, hi = ranges[joint]
        if not lo < angle < hi:
            continue
        probe = np.array([angle - step, angle + step])
        other = np.full(2, 20 * _DEG)  # the other joint at a walking-like angle
        hip, knee = (probe, other) if joint == "hip" else (other, probe)
        length, arm_h, arm_k = (np.diff(v)[0] for v in model.sample(hip, knee).lumped(muscle))
        jump_arm = max(abs(arm_h), abs(arm_k))
        if abs(length) <= fit.margin * LENGTH_TOLERANCE and jump_arm <= fit.margin * MOMENT_ARM_TOLERANCE:
            continue
        ranges[joint] = [lo, angle - step] if angle > 0 else [angle + step, hi]
        limits.append({"joint": joint, "reason": f"conditional path point {point}", "angle": angle,
                       "length_jump": float(length), "moment_arm_jump": float(jump_arm)})
    return (tuple(ranges["hip"]), tuple(ranges["knee"])), limits


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def muscles_from_osim(path, side: str = "r", *, parts=None, coordinates=None,
                      knee_flexion_sign=None, fit: PathFit | None = None,
                      height: float | None = None, metadata: dict | None = None) -> Anatomy:
    """The four lumped hip muscles of an OpenSim model: parameters and fitted paths.

    Parameters
    ----------
    path : str or Path
        The subject's scaled ``.osim`` model.
    side : {"r", "l"}
        Which leg (the muscle and coordinate names end in ``_r`` or ``_l``).
    parts : dict, optional
        Lumped muscle -> OpenSim muscle names, for models whose names :data:`LUMPING` does not
        know.
    coordinates : dict, optional
        ``{"hip": name, "knee": name}``; default ``hip_flexion_<side>``, ``knee_angle_<side>``
        (hip positive in flexion).
    knee_flexion_sign : {+1, -1}, optional
        Sign of the knee coordinate in flexion; default from its range (checked against the
        hamstrings' path).
    fit : PathFit, optional
        Walking range, grids, order search.
    height : float, optional
        Subject height [m] (the model does not store it); needed to scale this anatomy later.
    metadata : dict, optional
        Extra provenance (licence, citation, ...) merged into ``Anatomy.metadata``.

    Returns
    -------
    Anatomy
        iliopsoas, rectus femoris, gluteus maximus, hamstrings; ``subject_mass`` is the model's
        total body mass [kg]; ``metadata["fit"]`` gives each muscle's order and largest errors.

    Raises
    ------
    ImportError
        Without the optional ``opensim`` package (``pip install 'exotendon[opensim]'``).
    ExotendonError
        A missing file, muscle or coordinate, or a knee convention that cannot be told.
    """
    fit = PathFit() if fit is None else fit
    model = _Model(path, side, parts, coordinates, knee_flexion_sign)
    grids = [model.sample(*fit.grid(centres=c)) for c in (False, True)]
    muscles, reports = [], {}
    for name in LUMPING:
        ranges, limits = _ranges(model, name, fit)
        data = []
        for g in grids:
            keep = _inside(g.hip, g.knee, ranges)
            data.append(tuple(a[keep] for a in (g.hip, g.knee, *g.lumped(name))))
        muscle_fit = dataclasses.replace(fit, hip_range=ranges[0], knee_range=ranges[1])
        path_model, report = fit_path(name, data[0], data[1], muscle_fit)
        report["range_limits"] = limits
        reports[name] = report
        muscles.append(LumpedMuscle(path=path_model, name=name, **model.parameters(name)))
        errors = [report[k] for k in ("max_length_error", "max_hip_moment_arm_error", "max_knee_moment_arm_error")]
        bars = (LENGTH_TOLERANCE, MOMENT_ARM_TOLERANCE, MOMENT_ARM_TOLERANCE)
        report["meets_error_bars"] = all(e <= b for e, b in zip(errors, bars))
        if not report["meets_error_bars"]:
            warnings.warn(f"{model.path}: {name}: no polynomial up to order {fit.max_order} meets the error bars "
                          f"(length {errors[0] * 1e3:.2f} mm, moment arms {errors[1] * 1e3:.2f} / "
                          f"{errors[2] * 1e3:.2f} mm)", stacklevel=2)
    osim = model.osim
    meta = {
        "source": {"file": model.path.name, "sha256": _sha256(model.path)},
        "side": side,
        "coordinates": dict(model.coordinate_names),
        "knee_flexion_sign_of_model": model.knee_sign,
        "opensim_version": osim.GetVersion().split("-")[0],
        "conventions": "angles in rad, hip and knee positive in flexion; moment arm = -dL/dq [m]",
        "fit": {"hip_range": list(fit.hip_range), "knee_range": list(fit.knee_range), "hip_step": fit.hip_step,
                "knee_step": fit.knee_step, "length_tolerance": LENGTH_TOLERANCE,
                "moment_arm_tolerance": MOMENT_ARM_TOLERANCE, "margin": fit.margin, "muscles": reports},
    }
    for key, value in (metadata or {}).items():  # dicts are merged one level deep
        both_dicts = isinstance(value, dict) and isinstance(meta.get(key), dict)
        meta[key] = {**meta[key], **value} if both_dicts else value
    return Anatomy(tuple(muscles), subject_mass=model.body_mass(), subject_height=height, metadata=meta)
