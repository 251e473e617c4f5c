"""Scene configuration: YAML -> frozen, validated dataclasses (no MuJoCo, no rclpy).

A scene file is a YAML mapping, either the scene itself or a document with a top-level ``scene:``
mapping (so an experiment scenario that embeds its scene can be passed as it is). Every field,
its unit and its default is listed in ``docs/bridge.md``; a bad or unknown field raises
:class:`~coop_estimator.errors.ConfigurationError` whose ``field`` is the dotted path, e.g.
``scene.robots[2].grasp.xyz``.

Frames (docs/conventions.md): ``world`` is robot 0's base. ``base`` of robot k is its *nominal*
pose ``T_world_base_k`` (what the controllers know); the simulation places the arm at the *true*
pose ``T_world_base_k @ T_err_k`` with ``T_err_k`` the configured calibration error (translation
and Euler angles expressed in the nominal base frame). ``grasp`` is ``T_obj_ee_k``; ``object.pose``
the initial ``T_world_obj``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
import yaml

from coop_estimator.errors import ConfigurationError
from coop_estimator.spatial import rpy_to_matrix, make_transform
from coop_sim_bridge.robot_catalog import MODELS, PROFILES, default_armature, default_gains, model_info

ROOT = "scene"


# ------------------------------------------------------------------------------------------ helpers
def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64, copy=True)
    a.setflags(write=False)
    return a


def _vector(path: str, value: object, size: int | None = None, *, low: float | None = None,
            high: float | None = None, strict_low: bool = False) -> np.ndarray:
    """A finite float vector (read-only copy) of ``size`` entries, each within the bounds."""
    expected = f"a list of {size} finite numbers" if size else "a list of finite numbers"
    if low is not None:
        expected += f", each {'>' if strict_low else '>='} {low:g}"
    if high is not None:
        expected += f", each <= {high:g}"
    if isinstance(value, (str, bytes, bool)) or value is None:
        raise ConfigurationError(path, value, expected)
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ConfigurationError(path, value, expected) from exc
    if arr.ndim != 1 or (size is not None and arr.shape[0] != size) or not np.all(np.isfinite(arr)):
        raise ConfigurationError(path, value, expected)
    if low is not None and (np.any(arr <= low) if strict_low else np.any(arr < low)):
        raise ConfigurationError(path, value, expected)
    if high is not None and np.any(arr > high):
        raise ConfigurationError(path, value, expected)
    return _frozen(arr)


def _per_joint(path: str, value: object, n: int, *, low: float = 0.0, strict_low: bool = False) -> np.ndarray:
    """A scalar (broadcast) or an n-list, every entry >= low (> low if strict)."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [float(value)] * n
    return _vector(path, value, n, low=low, strict_low=strict_low)


def _number(path: str, value: object, *, low: float | None = None, high: float | None = None,
            strict_low: bool = False) -> float:
    expected = "a finite number"
    if low is not None:
        expected += f" {'>' if strict_low else '>='} {low:g}"
    if high is not None:
        expected += f" <= {high:g}"
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise ConfigurationError(path, value, expected)
    v = float(value)
    if low is not None and (v <= low if strict_low else v < low):
        raise ConfigurationError(path, value, expected)
    if high is not None and v > high:
        raise ConfigurationError(path, value, expected)
    return v


def _integer(path: str, value: object, low: int, high: int | None = None) -> int:
    expected = f"an integer >= {low}" + (f" and <= {high}" if high is not None else "")
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigurationError(path, value, expected)
    if value < low or (high is not None and value > high):
        raise ConfigurationError(path, value, expected)
    return int(value)


class _Fields:
    """Reads a YAML mapping at a dotted ``path``; unknown keys are refused by :meth:`done`."""

    def __init__(self, path: str, value: object) -> None:
        if not isinstance(value, Mapping):
            raise ConfigurationError(path, value, "a mapping")
        self.path = path
        self._data = dict(value)
        self._used: set[str] = set()

    def has(self, key: str) -> bool:
        return key in self._data and self._data[key] is not None

    def raw(self, key: str, default: Any = None) -> Any:
        self._used.add(key)
        value = self._data.get(key)
        return default if value is None else value

    def get(self, key: str, convert: Callable[[str, Any], Any], default: Any = None, *,
            required: bool = False) -> Any:
        self._used.add(key)
        sub = f"{self.path}.{key}"
        if key not in self._data or self._data[key] is None:
            if required:
                raise ConfigurationError(sub, None, "a value (required field)")
            return default
        return convert(sub, self._data[key])

    def sub(self, key: str) -> str:
        return f"{self.path}.{key}"

    def done(self, allowed_extra: tuple[str, ...] = ()) -> None:
        unknown = sorted(set(self._data) - self._used - set(allowed_extra))
        if unknown:
            raise ConfigurationError(f"{self.path}.{unknown[0]}", self._data[unknown[0]],
                                     f"no such field here; known fields: {sorted(self._used | set(allowed_extra))}")


def _name(path: str, value: Any) -> str:
    if not isinstance(value, str) or not value:
        raise ConfigurationError(path, value, "a non-empty string")
    return value


def _flag(path: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ConfigurationError(path, value, "true or false")
    return value


def _prefixed(path: str, build: Callable[[], Any]) -> Any:
    """Run a dataclass constructor; re-raise its ConfigurationError with the dotted ``path`` prefix."""
    try:
        return build()
    except ConfigurationError as exc:
        raise ConfigurationError(f"{path}.{exc.field}", exc.value, exc.expected) from exc


def _choice(choices: tuple[str, ...]) -> Callable[[str, Any], str]:
    def convert(path: str, value: Any) -> str:
        if not isinstance(value, str) or value not in choices:
            raise ConfigurationError(path, value, f"one of {list(choices)}")
        return value
    return convert


# ------------------------------------------------------------------------------------------ poses
@dataclass(frozen=True)
class Pose:
    """A pose given as translation and Euler angles (docs/conventions.md).

    Attributes:
        xyz: (3,) [m].
        rpy: (3,) [rad] roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll).
    """

    xyz: np.ndarray = field(default_factory=lambda: _frozen(np.zeros(3)))
    rpy: np.ndarray = field(default_factory=lambda: _frozen(np.zeros(3)))

    def __post_init__(self) -> None:
        object.__setattr__(self, "xyz", _vector("xyz", self.xyz, 3))
        object.__setattr__(self, "rpy", _vector("rpy", self.rpy, 3))

    @property
    def matrix(self) -> np.ndarray:
        """(4, 4) homogeneous transform."""
        return make_transform(rpy_to_matrix(self.rpy), self.xyz)

    @property
    def is_identity(self) -> bool:
        return not np.any(self.xyz) and not np.any(self.rpy)


def _pose(path: str, value: object) -> Pose:
    f = _Fields(path, value)
    pose = Pose(xyz=f.get("xyz", lambda p, v: _vector(p, v, 3), np.zeros(3)),
                rpy=f.get("rpy", lambda p, v: _vector(p, v, 3), np.zeros(3)))
    f.done()
    return pose


# ------------------------------------------------------------------------------------------ parts
@dataclass(frozen=True)
class PhysicsConfig:
    """Attributes: timestep [s] (> 0, <= 0.01); gravity (3,) [m/s^2] in world; solver_iterations."""

    timestep: float = 0.001
    gravity: np.ndarray = field(default_factory=lambda: _frozen([0.0, 0.0, -9.81]))
    solver_iterations: int = 100

    def __post_init__(self) -> None:
        object.__setattr__(self, "timestep", _number("timestep", self.timestep, low=0.0, high=0.01,
                                                     strict_low=True))
        object.__setattr__(self, "gravity", _vector("gravity", self.gravity, 3))
        object.__setattr__(self, "solver_iterations", _integer("solver_iterations", self.solver_iterations, 1))


@dataclass(frozen=True)
class SoftConstraint:
    """MuJoCo constraint softness (solref = [timeconst [s], dampratio], solimp = 5 numbers).

    For the grasp welds this is the grasp compliance: a larger ``timeconst`` is a softer grasp.
    Keep ``timeconst >= 2 * timestep`` (MuJoCo's stability rule).
    """

    solref: np.ndarray = field(default_factory=lambda: _frozen([0.02, 1.0]))
    solimp: np.ndarray = field(default_factory=lambda: _frozen([0.9, 0.95, 0.001, 0.5, 2.0]))

    def __post_init__(self) -> None:
        object.__setattr__(self, "solref", _vector("solref", self.solref, 2, low=0.0, strict_low=True))
        solimp = _vector("solimp", self.solimp, 5, low=0.0)
        if not (solimp[0] < 1.0 and solimp[1] < 1.0 and solimp[0] <= solimp[1]):
            raise ConfigurationError("solimp", solimp.tolist(), "0 <= dmin <= dmax < 1 in [dmin, dmax, width, mid, power]")
        object.__setattr__(self, "solimp", solimp)


def _soft(path: str, value: object) -> SoftConstraint:
    f = _Fields(path, value)
    kwargs = {k: f.get(k, lambda p, v: v) for k in ("solref", "solimp") if f.has(k)}
    f.done(("solref", "solimp"))
    return _prefixed(path, lambda: SoftConstraint(**kwargs))


@dataclass(frozen=True)
class ObjectConfig:
    """The carried object: a box or a cylinder (solid, or a pipe with ``inner_radius`` > 0).

    Attributes:
        shape: ``"box"`` or ``"cylinder"``.
        size: (3,) [m] box extents along object x, y, z (full lengths, not halves).
        radius, length, inner_radius: [m] cylinder; its axis is the object x axis.
        mass: [kg] > 0.
        inertia: (3,) [kg m^2] principal moments about the CoM in object axes (default: uniform body).
        pose: initial T_world_obj (the object frame is at the CoM).
        friction: (3,) MuJoCo [sliding, torsional, rolling] friction against the obstacles.
    """

    shape: str
    mass: float
    pose: Pose
    size: np.ndarray | None = None
    radius: float = 0.0
    length: float = 0.0
    inner_radius: float = 0.0
    inertia: np.ndarray | None = None
    friction: np.ndarray = field(default_factory=lambda: _frozen([0.5, 0.005, 0.0001]))

    def __post_init__(self) -> None:
        if self.shape not in ("box", "cylinder"):
            raise ConfigurationError("shape", self.shape, "one of ['box', 'cylinder']")
        object.__setattr__(self, "mass", _number("mass", self.mass, low=0.0, strict_low=True))
        if self.shape == "box":
            object.__setattr__(self, "size", _vector("size", self.size, 3, low=0.0, strict_low=True))
        else:
            _number("radius", self.radius, low=0.0, strict_low=True)
            _number("length", self.length, low=0.0, strict_low=True)
            _number("inner_radius", self.inner_radius, low=0.0, high=self.radius)
            if self.inner_radius >= self.radius:
                raise ConfigurationError("inner_radius", self.inner_radius, f"< radius = {self.radius}")
        inertia = self.default_inertia() if self.inertia is None else _vector(
            "inertia", self.inertia, 3, low=0.0, strict_low=True)
        a, b, c = inertia
        if a + b < c or b + c < a or a + c < b:
            raise ConfigurationError("inertia", inertia.tolist(), "principal moments satisfying the triangle inequality")
        object.__setattr__(self, "inertia", _frozen(inertia))
        object.__setattr__(self, "friction", _vector("friction", self.friction, 3, low=0.0))

    def default_inertia(self) -> np.ndarray:
        """Principal inertia of the uniform body [kg m^2] (object axes)."""
        m = self.mass
        if self.shape == "box":
            x, y, z = self.size
            return np.array([m * (y * y + z * z), m * (x * x + z * z), m * (x * x + y * y)]) / 12.0
        r2 = self.radius ** 2 + self.inner_radius ** 2  # thick-walled tube, axis along x
        axial = 0.5 * m * r2
        transverse = m * (3.0 * r2 + self.length ** 2) / 12.0
        return np.array([axial, transverse, transverse])


def _object(path: str, value: object) -> ObjectConfig:
    f = _Fields(path, value)
    shape = f.get("shape", _choice(("box", "cylinder")), required=True)
    pose = f.get("pose", _pose, Pose())
    kwargs: dict[str, Any] = {}
    if shape == "box":
        kwargs["size"] = f.get("size", lambda p, v: _vector(p, v, 3, low=0.0, strict_low=True), required=True)
    else:
        kwargs["radius"] = f.get("radius", lambda p, v: _number(p, v, low=0.0, strict_low=True), required=True)
        kwargs["length"] = f.get("length", lambda p, v: _number(p, v, low=0.0, strict_low=True), required=True)
        kwargs["inner_radius"] = f.get("inner_radius", lambda p, v: _number(p, v, low=0.0), 0.0)
        if kwargs["inner_radius"] >= kwargs["radius"]:
            raise ConfigurationError(f.sub("inner_radius"), kwargs["inner_radius"], f"< radius = {kwargs['radius']}")
    mass = f.get("mass", lambda p, v: _number(p, v, low=0.0, strict_low=True))
    density = f.get("density", lambda p, v: _number(p, v, low=0.0, strict_low=True))
    if (mass is None) == (density is None):
        raise ConfigurationError(f.sub("mass"), mass, "exactly one of mass [kg] or density [kg/m^3]")
    if mass is None:
        if shape == "box":
            volume = float(np.prod(kwargs["size"]))
        else:
            volume = np.pi * (kwargs["radius"] ** 2 - kwargs["inner_radius"] ** 2) * kwargs["length"]
        mass = density * volume
    kwargs["inertia"] = f.get("inertia", lambda p, v: _vector(p, v, 3, low=0.0, strict_low=True))
    kwargs["friction"] = f.get("friction", lambda p, v: _vector(p, v, 3, low=0.0), _frozen([0.5, 0.005, 0.0001]))
    f.done()
    return _prefixed(path, lambda: ObjectConfig(shape=shape, mass=mass, pose=pose, **kwargs))


@dataclass(frozen=True)
class ObstacleConfig:
    """A fixed obstacle (the object collides with it; the robots do not).

    Attributes:
        name: unique name.
        shape: ``"cylinder"`` (axis = obstacle z) or ``"box"``.
        pose: T_world_obstacle (the geometric centre).
        radius, length: [m] cylinder; size: (3,) [m] box full extents.
        friction: (3,) MuJoCo friction; contact: softness of the object-obstacle contact.
    """

    name: str
    shape: str
    pose: Pose
    radius: float = 0.0
    length: float = 0.0
    size: np.ndarray | None = None
    friction: np.ndarray = field(default_factory=lambda: _frozen([0.5, 0.005, 0.0001]))
    contact: SoftConstraint = field(default_factory=lambda: SoftConstraint(solref=[0.01, 1.0]))

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigurationError("name", self.name, "a non-empty string")
        if self.shape not in ("cylinder", "box"):
            raise ConfigurationError("shape", self.shape, "one of ['cylinder', 'box']")
        if self.shape == "cylinder":
            _number("radius", self.radius, low=0.0, strict_low=True)
            _number("length", self.length, low=0.0, strict_low=True)
        else:
            object.__setattr__(self, "size", _vector("size", self.size, 3, low=0.0, strict_low=True))


def _obstacle(path: str, value: object) -> ObstacleConfig:
    f = _Fields(path, value)
    name = f.get("name", _name, required=True)
    shape = f.get("shape", _choice(("cylinder", "box")), required=True)
    kwargs: dict[str, Any] = {"pose": f.get("pose", _pose, required=True)}
    if shape == "cylinder":
        kwargs["radius"] = f.get("radius", lambda p, v: _number(p, v, low=0.0, strict_low=True), required=True)
        kwargs["length"] = f.get("length", lambda p, v: _number(p, v, low=0.0, strict_low=True), required=True)
    else:
        kwargs["size"] = f.get("size", lambda p, v: _vector(p, v, 3, low=0.0, strict_low=True), required=True)
    if f.has("friction"):
        kwargs["friction"] = f.get("friction", lambda p, v: _vector(p, v, 3, low=0.0))
    if f.has("contact"):
        kwargs["contact"] = f.get("contact", _soft)
    f.done(("friction", "contact"))
    return _prefixed(path, lambda: ObstacleConfig(name=name, shape=shape, **kwargs))


@dataclass(frozen=True)
class JointNoise:
    """Gaussian measurement noise (standard deviations, per joint (n,)) of the joint state.

    Attributes: position [rad], velocity [rad/s], torque [N m] (tau_J); all >= 0.
    """

    position: np.ndarray
    velocity: np.ndarray
    torque: np.ndarray

    def __post_init__(self) -> None:
        n = len(np.atleast_1d(self.position))
        for name in ("position", "velocity", "torque"):
            object.__setattr__(self, name, _per_joint(name, getattr(self, name), n))


@dataclass(frozen=True)
class ToolConfig:
    """Tool between the wrist F/T sensor and the grasp (ESTUN profile).

    Attributes:
        mass: [kg] > 0; com: (3,) [m] CoM in the flange frame; inertia: (3,) [kg m^2] principal
        moments about the CoM (flange axes); tcp: T_flange_tcp, the grasp (ee) frame on the tool.
    """

    mass: float = 1.0
    com: np.ndarray = field(default_factory=lambda: _frozen([0.0, 0.0, 0.05]))
    inertia: np.ndarray = field(default_factory=lambda: _frozen([2e-3, 2e-3, 1e-3]))
    tcp: Pose = field(default_factory=lambda: Pose(xyz=[0.0, 0.0, 0.12]))

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _number("mass", self.mass, low=0.0, strict_low=True))
        object.__setattr__(self, "com", _vector("com", self.com, 3))
        object.__setattr__(self, "inertia", _vector("inertia", self.inertia, 3, low=0.0, strict_low=True))


@dataclass(frozen=True)
class FtSensorConfig:
    """Wrist F/T sensor measurement model: reading = true wrench + bias + N(0, noise_std^2).

    Attributes: bias (6,) [N, N m]; noise_std (6,) [N, N m] >= 0 (sensor frame, [f; mu]).
    """

    bias: np.ndarray = field(default_factory=lambda: _frozen(np.zeros(6)))
    noise_std: np.ndarray = field(default_factory=lambda: _frozen(np.zeros(6)))

    def __post_init__(self) -> None:
        object.__setattr__(self, "bias", _vector("bias", self.bias, 6))
        object.__setattr__(self, "noise_std", _vector("noise_std", self.noise_std, 6, low=0.0))


@dataclass(frozen=True)
class RobotConfig:
    """One arm of the cell.

    Attributes:
        id: robot id (0 .. N-1); topics and ground-truth arrays are ordered by it.
        model: catalog name (``panda``, ``ur10``); urdf: MuJoCo URDF path (default: the catalog's).
        profile: ``panda_fci`` or ``estun_ethercat``.
        base: nominal T_world_base (robot 0: identity, it defines world).
        calibration_error: T_err, true base = base @ T_err.
        grasp: T_obj_ee (None: the arm does not hold the object; it starts at ``q_init``).
        q_guess: (n,) [rad] start of the initial IK; q_init: (n,) [rad] start config without grasp.
        stiffness, damping: (n,) joint loop gains [N m/rad], [N m s/rad].
        armature: (n,) [kg m^2] reflected rotor inertia.
        noise: joint state measurement noise.
        max_consecutive_missed: commands missed in a row that stop the arm (communication violation).
        cycle_steps: physics steps per hardware cycle (Panda 1; ESTUN default 5).
        rate_limiting: Panda: limit commands to the jerk/acceleration/velocity bounds instead of a
            reflex (libfranka's ``limit_rate``, on in franka_ros); default off.
        following_error_window: (n,) [rad] ESTUN |set-point - actual| that faults the axis.
        tool, ft_sensor: ESTUN wrist tool and F/T sensor (None for the Panda).
    """

    id: int
    model: str
    profile: str
    base: Pose
    calibration_error: Pose
    grasp: Pose | None
    q_guess: np.ndarray
    q_init: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    armature: np.ndarray
    noise: JointNoise
    max_consecutive_missed: int
    cycle_steps: int
    urdf: Path
    rate_limiting: bool = False
    following_error_window: np.ndarray | None = None
    tool: ToolConfig | None = None
    ft_sensor: FtSensorConfig | None = None

    def __post_init__(self) -> None:
        _integer("id", self.id, 0, 255)
        info = model_info(self.model)
        if self.profile not in info.profiles:
            raise ConfigurationError("profile", self.profile, f"a profile of model {self.model!r}: {list(info.profiles)}")
        n = info.n
        for name in ("q_guess", "q_init", "armature", "damping"):
            object.__setattr__(self, name, _vector(name, getattr(self, name), n,
                                                   low=None if name.startswith("q_") else 0.0))
        object.__setattr__(self, "stiffness", _vector("stiffness", self.stiffness, n, low=0.0, strict_low=True))
        if self.noise.position.shape != (n,):
            raise ConfigurationError("joint_noise", self.noise.position.tolist(), f"{n} entries per array")
        _integer("max_consecutive_missed", self.max_consecutive_missed, 1)
        _integer("cycle_steps", self.cycle_steps, 1)
        estun = self.profile == "estun_ethercat"
        if not estun and self.cycle_steps != 1:
            raise ConfigurationError("cycle_steps", self.cycle_steps, "1 for panda_fci (the FCI cycle is the physics step)")
        for name in _ESTUN_ONLY:
            if (getattr(self, name) is None) == estun:
                raise ConfigurationError(name, getattr(self, name),
                                         "a value for profile estun_ethercat" if estun else "nothing for profile panda_fci")
        if estun:
            object.__setattr__(self, "following_error_window", _vector(
                "following_error_window", self.following_error_window, n, low=0.0, strict_low=True))
        if self.rate_limiting is not False and (not isinstance(self.rate_limiting, bool) or estun):
            raise ConfigurationError("rate_limiting", self.rate_limiting,
                                     "true or false, for profile panda_fci only")
        if self.id == 0 and not self.base.is_identity:
            raise ConfigurationError("base", {"xyz": self.base.xyz.tolist(), "rpy": self.base.rpy.tolist()},
                                     "identity (robot 0's base is the world frame)")
        if self.id == 0 and not self.calibration_error.is_identity:
            raise ConfigurationError("calibration_error", {"xyz": self.calibration_error.xyz.tolist(),
                                                           "rpy": self.calibration_error.rpy.tolist()},
                                     "zero for robot 0 (its base defines the world frame)")

    @property
    def n(self) -> int:
        return MODELS[self.model].n

    @property
    def T_world_base_nominal(self) -> np.ndarray:
        return self.base.matrix

    @property
    def T_world_base_true(self) -> np.ndarray:
        """True base pose used by the simulation (nominal @ calibration error)."""
        return self.base.matrix @ self.calibration_error.matrix


_ESTUN_ONLY = ("following_error_window", "tool", "ft_sensor")


def _robot(path: str, value: object) -> RobotConfig:
    f = _Fields(path, value)
    rid = f.get("id", lambda p, v: _integer(p, v, 0, 255), required=True)
    model = f.get("model", lambda p, v: model_info(v, p).name, required=True)
    info = MODELS[model]
    profile = f.get("profile", _choice(PROFILES), required=True)
    if profile not in info.profiles:
        raise ConfigurationError(f.sub("profile"), profile, f"a profile of model {model!r}: {list(info.profiles)}")
    n = info.n
    urdf = f.get("urdf", lambda p, v: Path(str(v)).expanduser(), info.mujoco_urdf)
    if not urdf.is_file():
        raise ConfigurationError(f.sub("urdf") if f.has("urdf") else f.sub("model"), str(urdf),
                                 "an existing URDF file (example-robot-data installed?)")
    base = f.get("base", _pose, Pose())
    calib = f.get("calibration_error", _pose, Pose())
    grasp = f.get("grasp", _pose)
    q_guess = f.get("q_guess", lambda p, v: _vector(p, v, n), _frozen(info.q_guess))
    q_init = f.get("q_init", lambda p, v: _vector(p, v, n), q_guess)
    k_def, d_def = default_gains(model)
    stiffness = f.get("stiffness", lambda p, v: _per_joint(p, v, n, strict_low=True), _frozen(k_def))
    damping = f.get("damping", lambda p, v: _per_joint(p, v, n), _frozen(d_def))
    armature = f.get("armature", lambda p, v: _per_joint(p, v, n), _frozen(default_armature(model)))
    noise = f.get("joint_noise", lambda p, v: _noise(p, v, n), JointNoise(np.zeros(n), np.zeros(n), np.zeros(n)))
    max_missed = f.get("max_consecutive_missed", lambda p, v: _integer(p, v, 1), 20)
    estun = profile == "estun_ethercat"
    rate_limiting = f.get("rate_limiting", _flag, False)
    cycle_steps = f.get("cycle_steps", lambda p, v: _integer(p, v, 1), 5 if estun else 1)
    if not estun:
        if cycle_steps != 1:
            raise ConfigurationError(f.sub("cycle_steps"), cycle_steps, "1 for panda_fci (the FCI cycle is the physics step)")
        for key in _ESTUN_ONLY:
            if f.has(key):
                raise ConfigurationError(f.sub(key), f.raw(key), "nothing: this field is only valid for profile estun_ethercat")
        window = tool = ft = None
    else:
        window = f.get("following_error_window", lambda p, v: _per_joint(p, v, n, strict_low=True),
                       _frozen(np.full(n, 0.02)))
        tool = f.get("tool", _tool, ToolConfig())
        ft = f.get("ft_sensor", _ft, FtSensorConfig())
    f.done(_ESTUN_ONLY)
    return _prefixed(path, lambda: RobotConfig(
        id=rid, model=model, profile=profile, base=base, calibration_error=calib, grasp=grasp,
        q_guess=q_guess, q_init=q_init, stiffness=stiffness, damping=damping, armature=armature,
        noise=noise, max_consecutive_missed=max_missed, cycle_steps=cycle_steps, urdf=urdf,
        rate_limiting=rate_limiting, following_error_window=window, tool=tool, ft_sensor=ft))


def _noise(path: str, value: object, n: int) -> JointNoise:
    f = _Fields(path, value)
    out = JointNoise(*(f.get(k, lambda p, v: _per_joint(p, v, n), _frozen(np.zeros(n)))
                       for k in ("position", "velocity", "torque")))
    f.done()
    return out


def _tool(path: str, value: object) -> ToolConfig:
    f = _Fields(path, value)
    d = ToolConfig()
    out = ToolConfig(mass=f.get("mass", lambda p, v: _number(p, v, low=0.0, strict_low=True), d.mass),
                     com=f.get("com", lambda p, v: _vector(p, v, 3), d.com),
                     inertia=f.get("inertia", lambda p, v: _vector(p, v, 3, low=0.0, strict_low=True), d.inertia),
                     tcp=f.get("tcp", _pose, d.tcp))
    f.done()
    return out


def _ft(path: str, value: object) -> FtSensorConfig:
    f = _Fields(path, value)
    out = FtSensorConfig(bias=f.get("bias", lambda p, v: _vector(p, v, 6), _frozen(np.zeros(6))),
                         noise_std=f.get("noise_std", lambda p, v: _per_joint(p, v, 6), _frozen(np.zeros(6))))
    f.done()
    return out


# ------------------------------------------------------------------------------------------ scene
@dataclass(frozen=True)
class SceneConfig:
    """A whole cell.

    Attributes:
        name: label.
        seed: seed of every measurement-noise generator (per robot and stream).
        physics: time step, gravity, solver.
        robots: arms sorted by id; ids are exactly 0 .. N-1.
        object: the carried object (None: no object, no grasps).
        grasp_weld: softness of the grasp welds (grasp compliance).
        obstacles: fixed obstacles.
    """

    name: str
    seed: int
    physics: PhysicsConfig
    robots: tuple[RobotConfig, ...]
    object: ObjectConfig | None
    grasp_weld: SoftConstraint
    obstacles: tuple[ObstacleConfig, ...]

    def __post_init__(self) -> None:
        if not self.robots:
            raise ConfigurationError(f"{ROOT}.robots", [], "at least one robot")
        ids = [r.id for r in self.robots]
        if ids != sorted(ids) or ids != list(range(len(ids))):
            raise ConfigurationError(f"{ROOT}.robots", ids, f"robots sorted with ids exactly 0 .. {len(ids) - 1}")
        names = [o.name for o in self.obstacles]
        for i, name in enumerate(names):
            if name in names[:i]:
                raise ConfigurationError(f"{ROOT}.obstacles[{i}].name", name, "a unique obstacle name")
        for r in self.robots:
            if r.grasp is not None and self.object is None:
                raise ConfigurationError(f"{ROOT}.robots[{r.id}].grasp", "given", "no grasp when the scene has no object")
        weld = self.grasp_weld.solref[0]
        if weld < 2.0 * self.physics.timestep:
            raise ConfigurationError(f"{ROOT}.grasp_weld.solref", self.grasp_weld.solref.tolist(),
                                     f"timeconst >= 2 * timestep = {2 * self.physics.timestep:g} s")

    @property
    def n_robots(self) -> int:
        return len(self.robots)


def scene_from_mapping(data: object, root: str = ROOT) -> SceneConfig:
    """Build a :class:`SceneConfig` from a parsed YAML mapping (the scene itself).

    Raises:
        ConfigurationError: the first bad field, named by its dotted path under ``root``.
    """
    f = _Fields(root, data)
    name = f.get("name", lambda p, v: str(v), "scene")
    seed = f.get("seed", lambda p, v: _integer(p, v, 0), 0)
    physics_in = _Fields(f.sub("physics"), f.raw("physics", {}))
    physics = PhysicsConfig(
        timestep=physics_in.get("timestep", lambda p, v: _number(p, v, low=0.0, high=0.01, strict_low=True), 0.001),
        gravity=physics_in.get("gravity", lambda p, v: _vector(p, v, 3), _frozen([0.0, 0.0, -9.81])),
        solver_iterations=physics_in.get("solver_iterations", lambda p, v: _integer(p, v, 1), 100))
    physics_in.done()
    robots_raw = f.raw("robots", None)
    if not isinstance(robots_raw, list) or not robots_raw:
        raise ConfigurationError(f.sub("robots"), robots_raw, "a non-empty list of robots")
    robots = [_robot(f"{root}.robots[{i}]", r) for i, r in enumerate(robots_raw)]
    seen: dict[int, int] = {}
    for i, r in enumerate(robots):
        if r.id in seen:
            raise ConfigurationError(f"{root}.robots[{i}].id", r.id, f"a unique id (robots[{seen[r.id]}] has id {r.id})")
        seen[r.id] = i
    if sorted(seen) != list(range(len(robots))):
        missing = sorted(set(range(len(robots))) - set(seen))
        raise ConfigurationError(f"{root}.robots", sorted(seen), f"ids 0 .. {len(robots) - 1} (missing {missing})")
    robots.sort(key=lambda r: r.id)
    obj = f.get("object", _object)
    weld = f.get("grasp_weld", _soft, SoftConstraint())
    obstacles_raw = f.raw("obstacles", [])
    if not isinstance(obstacles_raw, list):
        raise ConfigurationError(f.sub("obstacles"), obstacles_raw, "a list of obstacles")
    obstacles = tuple(_obstacle(f"{root}.obstacles[{i}]", o) for i, o in enumerate(obstacles_raw))
    f.done()
    return SceneConfig(name=name, seed=seed, physics=physics, robots=tuple(robots), object=obj,
                       grasp_weld=weld, obstacles=obstacles)


def load_scene(path: str | Path) -> SceneConfig:
    """Read a scene YAML file (a scene mapping, or a document with a top-level ``scene:`` mapping).

    Raises:
        ConfigurationError: missing/unreadable file (field ``scene_file``) or a bad field.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigurationError("scene_file", str(path), "an existing YAML file")
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        raise ConfigurationError("scene_file", str(path), f"valid YAML ({exc})") from exc
    if isinstance(data, Mapping) and "scene" in data:
        return scene_from_mapping(data["scene"])
    return scene_from_mapping(data)
