"""The control-law seam: what a control law gets every tick, what it returns, and what it knows a priori.

One robot's controller (:class:`coop_admittance.controller.CooperativeController`) is composed of

    own-wrench source (momentum observer | wrist F/T)  ->  consensus bank (seed 001 eq 11-15)
        ->  state machine (WAITING / RUNNING / HOLD / FAULT, relayed team health)
        ->  control law  ->  command interface of the arm (FCI velocity, CSP set-point, torque)

The first three are the same for every law; the law is chosen by the ``control.law`` parameter
(:data:`coop_admittance.laws.LAWS`). A law is a class with

* ``NAME`` (its parameter value), ``STAGES`` (names of its timed stages, for the benchmark),
  ``STATE_NAMES`` (the entries of its ``law_state``: adapted gains, parameter estimates, ...),
* optionally ``SHARED_NAMES`` with ``shared()`` (what it sends its out-neighbours in every bank,
  ``WrenchBank.law_shared``) and ``receive(sender, stamp_s, values)`` (an in-neighbour's, merged
  with its bank), and ``needs_bias_acceleration`` (the model's Jdot qd every tick),
* ``command_kind``: a :class:`~coop_admittance.records.CommandKind`, what its commands are. The
  controller maps it onto the arm's interface: velocities go to the FCI as they are and are
  integrated into CSP set-points (one hardware cycle each); torques need a torque interface;
  a combination that does not fit is refused when the controller is built,
* ``run(inp, stages, at)`` for a RUNNING tick, ``brake(inp, reason, stages, at)`` for any other
  tick with a valid sample (WAITING, HOLD, FAULT: bring the arm to rest within its limits) and
  ``hold(reason)`` for a tick on an invalid own sample (no kinematics: a command from what the
  law already knows). ``run`` and ``brake`` write the wall time of each of their ``STAGES`` into
  ``stages[at + i]`` [s].
* optionally ``reconfigure(config)``: take a new configuration between two ticks (what a running
  node's dynamic parameters change, e.g. filter gains); a law without it keeps its configuration
  for its lifetime and the node refuses such changes.

Laws are deterministic: the same inputs in the same order give bitwise the same outputs (lockstep
runs and offline replay rely on it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, ClassVar, NamedTuple, Protocol

import numpy as np

from coop_admittance.euler import Motion
from coop_admittance.object_model import ObjectModel
from coop_admittance.records import NO_LAW_STATE, ArmSample, CommandKind
from coop_estimator.errors import ConfigurationError
from coop_estimator.robot_model import RobotModel, RobotTerms
from coop_estimator.validation import as_positive, as_transform


def as_floats(values: object) -> list[float]:
    """A sample's vector as Python floats (an ndarray's ``tolist``, any other sequence element-wise):
    what the laws' per-tick float paths (``Clik.restart``) take."""
    return values.tolist() if isinstance(values, np.ndarray) else [float(x) for x in values]  # type: ignore[union-attr]


@dataclass(frozen=True)
class CooperativeTask:
    """What every robot of the team knows a priori about the carried object (seed 001 section VI).

    Attributes:
        obj: object model (mass, inertia about the CoM, object axes).
        T_obj_ee: N grasp offsets, (4, 4) pose of end effector k in the object frame.
        trajectory: desired object motion ``t [s] -> Motion`` (world, Euler), t from ``t_start``.
        t_start: [s] control time at which the trajectory's t = 0.
    """

    obj: ObjectModel
    T_obj_ee: tuple[np.ndarray, ...]
    trajectory: Callable[[float], Motion]
    t_start: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.obj, ObjectModel):
            raise ConfigurationError("obj", self.obj, "an ObjectModel")
        object.__setattr__(self, "T_obj_ee", tuple(as_transform(f"T_obj_ee[{k}]", T)
                                                   for k, T in enumerate(self.T_obj_ee)))
        if not callable(self.trajectory):
            raise ConfigurationError("trajectory", self.trajectory, "a callable t [s] -> Motion")
        object.__setattr__(self, "t_start", float(as_positive("t_start", self.t_start, allow_zero=True)))


@dataclass(frozen=True)
class LawContext:
    """What the controller hands a law when it builds it.

    Attributes:
        robot_id: i; team_size: N.
        model: the arm's model (grasp frame as end effector).
        dt: [s] nominal control period (one hardware cycle).
        T_world_base: (4, 4) NOMINAL pose of i's base in world (calibration).
        hardware_kind: the command interface of the arm (VELOCITY: Panda FCI, POSITION: CSP set-points,
            TORQUE: torque interface); a velocity law reads ``ArmSample.applied`` as velocities
            only on a VELOCITY arm.
        task: the cooperative task.
        counters: the controller's counters (a law adds its own keys, e.g. ``lost_commands``).
    """

    robot_id: int
    team_size: int
    model: RobotModel
    dt: float
    T_world_base: np.ndarray
    hardware_kind: CommandKind
    task: CooperativeTask
    counters: dict[str, int]


class LawInput(NamedTuple):
    """One tick's inputs to a law (world frame unless named).

    Attributes:
        t: [s] control instant; dt: [s] time since the previous tick (the nominal period on the first).
        sample: the own arm sample; terms: the model evaluated at it (FK, Jacobian, dynamics).
        T_world_ee: (4, 4) measured end-effector pose (forward kinematics, nominal base).
        h_own: (6,) [N, N m] own wrench on the object, about p_i.
        h_e: (N, 6) [N, N m] the collective estimate ^i h_e (seed 001 eq 15).
    """

    t: float
    dt: float
    sample: ArmSample
    terms: RobotTerms
    T_world_ee: np.ndarray
    h_own: np.ndarray
    h_e: np.ndarray


class LawOutput(NamedTuple):
    """A law's answer to one tick (arrays read-only or owned by the output).

    Attributes:
        command: (n,) in the unit of the law's ``command_kind``.
        h_o, gamma_env, h_int: (6,) [N, N m] the object wrench the law sees, the environment wrench
            on its input, the own internal wrench (zeros where the law has none).
        x_od, x_or, xd_or, x_di, x_ri: (6,) desired and reference object pose, reference object
            twist, the end effector's desired and reference poses (world, [p; phi]).
        law_state: the law's own state (its ``STATE_NAMES``).
    """

    command: np.ndarray
    h_o: np.ndarray
    gamma_env: np.ndarray
    h_int: np.ndarray
    x_od: np.ndarray
    x_or: np.ndarray
    xd_or: np.ndarray
    x_di: np.ndarray
    x_ri: np.ndarray
    law_state: np.ndarray = NO_LAW_STATE


class ControlLaw(Protocol):
    """The interface of a control law (module docstring)."""

    NAME: ClassVar[str]
    STAGES: ClassVar[tuple[str, ...]]
    STATE_NAMES: tuple[str, ...]
    command_kind: CommandKind

    def run(self, inp: LawInput, stages: list[float], at: int) -> LawOutput: ...

    def brake(self, inp: LawInput, reason: str, stages: list[float], at: int) -> LawOutput: ...

    def hold(self, reason: str) -> np.ndarray: ...


#: a law class: ``cls(config, context)``
LawFactory = Callable[[Any, LawContext], ControlLaw]
