"""One robot's decentralized controller (seed 001, Fig. 1), without ROS: the whole control tick.

Per tick of robot i, at the control instant t of its own arm sample (section VI):

1. own wrench h_i: momentum observer on tau_J (Panda) or the wrist F/T sensor (industrial arm),
2. the bank of N-1 consensus estimators ^i h_k (eq 11), merged with the in-neighbours' banks the
   node has handed to :meth:`CooperativeController.receive_bank`, gives ^i h_e (eq 15): this is
   what robot i publishes for its out-neighbours,
3. ^i h_o = G ^i h_e (eq 16) and the own internal part ^i h_Ii = Gamma_i V V^+ ^i h_e (eq 17), the
   grasp matrix on the virtual sticks of the current object reference (r_k = R_or p_k, the grasp
   offsets turned with the reference; coop_estimator.grasp.ObjectGrasp),
4. external admittance (eq 18-19) -> object reference x_or, closed chain (eq 10) -> x_di,
   internal admittance (eq 20) -> end-effector reference x_ri,
5. CLIK in the robot's own base frame (the reference is moved with the NOMINAL calibration
   T_world_base, as on a real cell) -> joint velocities within the arm's limits.

States (issue 5): WAITING until the own arm and every in-neighbour has been heard (and, on an F/T
arm, until the sensor bias is estimated); RUNNING; HOLD when an in-neighbour is stale beyond the
timeout, the own wrench is not finite, the wrist sensor is silent beyond the timeout, or the node
reports an invalid own sample (:meth:`CooperativeController.hold`); FAULT while the arm reports
an error. Outside RUNNING the command is CLIK's limited braking toward zero velocity (a real arm
reflexes on an instantaneous stop, so "zero velocity" is reached within the acceleration and
jerk limits).

Filters. The first ``warmup_s`` seconds after the FIRST entry into RUNNING pass the desired
trajectory through both filters while the observers converge (their residuals start at zero, as
on a real arm). When RUNNING resumes after HOLD or FAULT, both filters restart from their last
references, at rest (the arm braked there): the reference does not jump onto the desired
trajectory, which has moved on meanwhile; the admittance dynamics (eq 19, 20) bring it back. A
filter that is switched off passes the desired motion through, so in the positional case the
reference does jump (within CLIK's limits).

Everything here is deterministic: the same inputs in the same order give bitwise the same
outputs, which is what lockstep runs and offline replays rely on. Each tick also records the wall
time of its stages (:data:`STAGES`, :attr:`CooperativeController.stage_s`) for the benchmark.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Callable, NamedTuple

import numpy as np

from coop_admittance.adaptive_damping import AdaptiveDamping, AdaptiveDampingConfig, ConstantDamping
from coop_admittance.admittance import (ExternalAdmittance, ExternalAdmittanceConfig, InternalAdmittance,
                                        InternalAdmittanceConfig)
from coop_admittance.clik import Clik, ClikConfig
from coop_admittance.closed_chain import ClosedChain
from coop_admittance.euler import Motion, rotation
from coop_admittance.frames import BaseFrame
from coop_admittance.object_model import ObjectModel
from coop_estimator import team_health
from coop_estimator.consensus import ConsensusBank
from coop_estimator.errors import ConfigurationError
from coop_estimator.ft_sensor import FTProcessor, FTSensorConfig
from coop_estimator.graph import CommunicationGraph
from coop_estimator.grasp import ObjectGrasp
from coop_estimator.momentum_observer import MomentumObserver, MomentumObserverConfig
from coop_estimator.robot_model import PANDA_DEFAULT_FINGER_OPENING, PANDA_URDF, ROBOTS_DIR, UR10_URDF, RobotModel, RobotTerms
from coop_estimator.spatial import pose_vector
from coop_estimator.validation import as_int_in_range, as_positive, as_transform, as_vector

HARDWARE = ("panda_fci", "estun_ethercat")

#: Stages of one tick, in order; :attr:`CooperativeController.stage_s` holds their wall times [s].
STAGES = ("model", "own_wrench", "consensus", "state", "trajectory", "grasp", "external",
          "closed_chain", "internal", "clik", "output")


class State(IntEnum):
    """Controller states; values equal coop_msgs/ControllerStatus.STATE_*."""

    WAITING = 0
    RUNNING = 1
    HOLD = 2
    FAULT = 3


@dataclass(frozen=True)
class ControllerConfig:
    """Everything robot i knows a priori (seed 001 section VI). Validated on construction.

    Attributes:
        robot_id: i, in [0, N).
        graph: the strongly connected communication graph (only i's in-neighbours are used).
        model: ``"panda"`` or ``"ur10"`` (the Pinocchio model, coop_estimator.robot_model).
        hardware: ``"panda_fci"`` (joint velocity commands, tau_J feedback) or
            ``"estun_ethercat"`` (joint position set-points, wrist F/T feedback).
        dt: [s] nominal control period (1 ms FCI, 5 ms EtherCAT).
        T_world_base: (4, 4) NOMINAL pose of i's base in world (calibration).
        obj: object model (mass, inertia) for the external filter.
        T_obj_ee: N grasp offsets, (4, 4) pose of end effector k in the object frame.
        trajectory: desired object motion ``t [s] -> Motion`` (world, Euler), t from ``t_start``.
        t_start: [s] control time at which the trajectory's t = 0.
        k0: [1/s] consensus gain (eq 11); k0 * dt * in-degree <= 1.
        stale_timeout_s: [s] an in-neighbour (or the wrist sensor) older than this sends the
            robot to HOLD.
        observer: momentum-observer parameters (Panda); ``ft``: wrist-sensor parameters (ESTUN).
        ft_bias: (6,) known sensor bias (ESTUN) or ``None`` to estimate it from start-up samples.
        external, internal: filter gains, dead-zones and switches.
        adaptive: seed 000's adaptive damping for both filters, or ``None`` (constant damping).
        internal_wrench_desired: (6,) desired internal wrench on the object (seed 000), default 0.
        clik: CLIK gains.
        warmup_s: [s] filters pass the desired motion through for this long after RUNNING starts.
    """

    robot_id: int
    graph: CommunicationGraph
    model: str
    hardware: str
    dt: float
    T_world_base: np.ndarray
    obj: ObjectModel
    T_obj_ee: tuple[np.ndarray, ...]
    trajectory: Callable[[float], Motion]
    t_start: float = 0.0
    k0: float = 200.0
    stale_timeout_s: float = 0.05
    observer: MomentumObserverConfig | None = None
    ft: FTSensorConfig | None = None
    ft_bias: np.ndarray | None = None
    external: ExternalAdmittanceConfig = field(default_factory=lambda: ExternalAdmittanceConfig.seed001())
    internal: InternalAdmittanceConfig = field(default_factory=lambda: InternalAdmittanceConfig.seed001())
    adaptive: AdaptiveDampingConfig | None = None
    internal_wrench_desired: np.ndarray | None = None
    clik: ClikConfig = field(default_factory=ClikConfig)
    warmup_s: float = 0.25

    def __post_init__(self) -> None:
        if not isinstance(self.graph, CommunicationGraph):
            raise ConfigurationError("graph", self.graph, "a CommunicationGraph")
        n = self.graph.n
        as_int_in_range("robot_id", self.robot_id, 0, n - 1)
        if self.model not in ("panda", "ur10"):
            raise ConfigurationError("model", self.model, "'panda' or 'ur10'")
        if self.hardware not in HARDWARE:
            raise ConfigurationError("hardware", self.hardware, f"one of {HARDWARE}")
        object.__setattr__(self, "dt", as_positive("dt", self.dt))
        object.__setattr__(self, "T_world_base", as_transform("T_world_base", self.T_world_base))
        if len(self.T_obj_ee) != n:
            raise ConfigurationError("T_obj_ee", len(self.T_obj_ee), f"{n} grasp offsets (one per robot)")
        object.__setattr__(self, "T_obj_ee", tuple(as_transform(f"T_obj_ee[{k}]", T)
                                                   for k, T in enumerate(self.T_obj_ee)))
        if not callable(self.trajectory):
            raise ConfigurationError("trajectory", self.trajectory, "a callable t [s] -> Motion")
        object.__setattr__(self, "t_start", float(as_positive("t_start", self.t_start, allow_zero=True)))
        object.__setattr__(self, "k0", as_positive("k0", self.k0))
        in_degree = self.graph.in_degree(self.robot_id)
        if self.k0 * self.dt * in_degree > 1.0 + 1e-9:
            raise ConfigurationError("k0", self.k0, f"<= {1.0 / (self.dt * in_degree):g} 1/s "
                                     f"(k0 * dt * in-degree <= 1 with dt = {self.dt:g} s, in-degree {in_degree})")
        object.__setattr__(self, "stale_timeout_s", as_positive("stale_timeout_s", self.stale_timeout_s))
        object.__setattr__(self, "warmup_s", as_positive("warmup_s", self.warmup_s, allow_zero=True))
        if self.hardware == "panda_fci" and self.observer is None:
            raise ConfigurationError("observer", None, "MomentumObserverConfig for hardware 'panda_fci'")
        if self.hardware == "estun_ethercat" and self.ft is None:
            raise ConfigurationError("ft", None, "FTSensorConfig for hardware 'estun_ethercat'")
        if self.ft_bias is not None:
            object.__setattr__(self, "ft_bias", as_vector("ft_bias", self.ft_bias, 6, freeze=True))
        if self.internal_wrench_desired is not None:
            object.__setattr__(self, "internal_wrench_desired",
                               as_vector("internal_wrench_desired", self.internal_wrench_desired, 6, freeze=True))

    @property
    def team_size(self) -> int:
        return self.graph.n

    @property
    def in_neighbours(self) -> tuple[int, ...]:
        return self.graph.in_neighbours(self.robot_id)


@dataclass(frozen=True)
class ArmSample:
    """One sample of robot i's own arm (from coop_msgs/ArmState, plus the wrist sensor).

    Attributes:
        t: [s] control instant (the sample's stamp).
        seq: hardware cycle counter of the sample.
        q, qd: (n,) [rad, rad/s] joint positions and velocities.
        tau: (n,) [N m] measured link-side torques tau_J (Panda); may be zeros for ESTUN.
        wrist: (6,) [N, N m] raw wrist F/T reading (sensor frame, about its origin) or ``None``
            when no new reading came with this sample (the previous one is held, see HOLD).
        previous_command_lost: the node knows that the command of the previous tick reached the
            arm too late (realtime: the next sample was already there when it was sent), so the
            arm reused the command before it (see :meth:`CooperativeController.tick`). Only used
            when ``applied`` is unknown.
        applied: (n,) the command the arm applied over the cycle that ended at this sample
            (``ArmState.applied_command``: the Panda's dq_d, the CSP set-point in use); empty (0,)
            when the arm applies none (its control loop has not started, or an error stopped
            it: it is at rest); ``None`` when the arm does not report it.
    """

    t: float
    seq: int
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    wrist: np.ndarray | None = None
    previous_command_lost: bool = False
    applied: np.ndarray | None = None


_NO_AGES = np.zeros(0)
_NO_AGES.setflags(write=False)
_NO_HEALTH = np.zeros(0, dtype=np.uint8)
_NO_HEALTH.setflags(write=False)


class TickResult(NamedTuple):
    """What one tick produces (arrays are owned by the result; world frame unless named). An
    immutable NamedTuple: it is built every cycle.

    Attributes:
        state, reason: controller state after the tick and why (``""`` when RUNNING).
        command: (n,) joint velocities [rad/s] (Panda) or absolute joint set-points [rad] (ESTUN);
            ``None`` only from :meth:`CooperativeController.hold` on an ESTUN arm before any valid
            sample (no set-point is known: nothing may be sent).
        bank: (N, 6) [N, N m] ^i h_e (eq 15) to publish; row i is the own measurement.
        h_own, h_o, gamma_env, h_int: own wrench, ^i h_o (eq 16), estimated environment wrench on
            the external filter's input (generalized, before the dead-zone), ^i h_Ii (eq 17).
        x_od, x_or, xd_or, x_di, x_ri: (6,) desired / reference object pose, reference object
            velocity, closed-chain and internal-filter end-effector poses (in HOLD on an invalid
            sample, where they are unknown: the last measured end-effector pose).
        T_world_ee: (4, 4) measured end-effector pose (forward kinematics, nominal base); the last
            one known in HOLD on an invalid sample (identity before any valid sample).
        compute_s: [s] wall time of the tick.
        ages, health: (N,) relayed team health to publish with the bank (coop_estimator.team_health).
    """

    state: State
    reason: str
    command: np.ndarray | None
    bank: np.ndarray
    h_own: np.ndarray
    h_o: np.ndarray
    gamma_env: np.ndarray
    h_int: np.ndarray
    x_od: np.ndarray
    x_or: np.ndarray
    xd_or: np.ndarray
    x_di: np.ndarray
    x_ri: np.ndarray
    T_world_ee: np.ndarray
    compute_s: float
    ages: np.ndarray = _NO_AGES        # (0,) read-only: no team health
    health: np.ndarray = _NO_HEALTH

    @property
    def x_ee(self) -> np.ndarray:
        """(6,) [m, rad] measured end-effector pose [p; phi], world (principal Euler branch;
        computed on demand: the node needs it only for the status message)."""
        return pose_vector(self.T_world_ee)


_ZEROS6 = np.zeros(6)
_ZEROS6.setflags(write=False)


def _six(name: str, value: object) -> list[float]:
    """A (6,) motion of the desired trajectory as six Python floats (shape checked as the filters'
    ``step`` does; finiteness is checked where the floats are used)."""
    if type(value) is np.ndarray and value.shape == (6,) and value.dtype == np.float64:
        return value.tolist()
    return as_vector(name, value, 6).tolist()


def robot_model(cfg: ControllerConfig) -> RobotModel:
    """The arm's model with the GRASP frame as end effector.

    Panda: ``panda_hand_tcp`` (between the fingertips). An arm with a wrist F/T sensor and a tool
    (ESTUN profile): the tool centre point, fixed to the flange (the sensor frame, the URDF's end
    effector) at ``ft.T_sensor_ee``; the bridge places the grasp there too (its IK removes the
    TCP offset), so CLIK, the wrench's reference point and the grasp matrix use the same point.
    """
    base = RobotModel.from_name(cfg.model)
    if cfg.ft is None or np.array_equal(cfg.ft.T_sensor_ee, np.eye(4)):
        return base
    urdf = {"panda": PANDA_URDF, "ur10": UR10_URDF}[cfg.model]
    locked = ({"panda_finger_joint1": PANDA_DEFAULT_FINGER_OPENING, "panda_finger_joint2": PANDA_DEFAULT_FINGER_OPENING}
              if cfg.model == "panda" else None)
    return RobotModel.from_urdf(ROBOTS_DIR / urdf, "coop_grasp", locked_joints=locked, limits=base.limits,
                                T_parent_ee=cfg.ft.T_sensor_ee, ee_parent_frame=base.ee_frame, name=cfg.model)


class CooperativeController:
    """Robot i's estimator-controller chain (module docstring). Not thread-safe: one tick at a time.

    Attributes:
        state, reason: current state and why.
        counters: ``ticks``, ``stale_events`` (entries into HOLD for a stale neighbour),
            ``invalid_inputs`` (:meth:`hold` calls), ``wrist_missing`` (ticks without a new wrist
            reading on an F/T arm), ``gaps`` (ticks more than 1.5 periods after the previous one),
            ``lost_commands`` (ticks told that the previous command came too late).
        stage_s: wall time [s] of each of :data:`STAGES` in the last :meth:`tick` (stages that did
            not run are 0).
    """

    def __init__(self, config: ControllerConfig) -> None:
        self.config = config
        cfg = config
        self.model = robot_model(cfg)
        self.base = BaseFrame(cfg.T_world_base)
        self._R_wb = cfg.T_world_base[:3, :3].copy()
        self._in_neighbours = cfg.in_neighbours
        self.bank = ConsensusBank.from_graph(cfg.graph, cfg.robot_id, cfg.k0, cfg.dt,
                                             stale_timeout_s=cfg.stale_timeout_s)
        self.team = team_health.TeamHealth(cfg.robot_id, cfg.team_size, cfg.in_neighbours, cfg.stale_timeout_s)
        self.observer = (MomentumObserver(self.model, cfg.observer, self._R_wb)
                         if cfg.hardware == "panda_fci" else None)
        self.ft = FTProcessor(cfg.ft) if cfg.hardware == "estun_ethercat" else None
        if self.ft is not None and cfg.ft_bias is not None:
            self.ft.set_bias(cfg.ft_bias)
        ext_law = AdaptiveDamping(cfg.adaptive) if cfg.adaptive else ConstantDamping()
        int_law = AdaptiveDamping(cfg.adaptive) if cfg.adaptive else ConstantDamping()
        self.external = ExternalAdmittance(cfg.external, cfg.obj, ext_law)
        self.internal = InternalAdmittance(cfg.internal, int_law)
        self.chain = ClosedChain(cfg.T_obj_ee[cfg.robot_id])
        self._p_obj_ee = np.array([T[:3, 3] for T in cfg.T_obj_ee])  # (N, 3) virtual sticks in obj axes
        self.grasp = ObjectGrasp(self._p_obj_ee, cfg.robot_id)
        self.clik = Clik.from_model(self.model, cfg.clik)
        self.state = State.WAITING
        self.reason = "waiting for the own arm"
        self._heard: set[int] = set()
        self._arm_ok = True
        self._arm_text = ""
        self._last_t: float | None = None
        self._first_running: float | None = None
        self._filters_live = False
        self._phi_ee: tuple[float, float, float] | None = None  # phi of the last x_di (branch reference)
        self._T_world_ee = np.eye(4)
        self._setpoint: np.ndarray | None = None
        self._h_wrist = _ZEROS6
        self._last_wrist_t: float | None = None
        self.counters = {"ticks": 0, "stale_events": 0, "invalid_inputs": 0, "wrist_missing": 0, "gaps": 0,
                         "lost_commands": 0}
        self._applied = np.zeros(self.model.n)  # the last command the arm applied, as far as known
        self._applied_prev: tuple[int, np.ndarray] | None = None  # (seq, applied) of the previous sample
        self._ever_running = False
        self._team_info = False  # banks carry the relayed team health (off for banks without it)
        self._h_int_d = None if cfg.internal_wrench_desired is None else cfg.internal_wrench_desired.tolist()
        self.stage_s = [0.0] * len(STAGES)

    # ----------------------------------------------------------------------------- inputs
    def receive_bank(self, sender: int, stamp_s: float, bank: np.ndarray, ages: np.ndarray | None = None,
                     health: np.ndarray | None = None) -> None:
        """Merge an in-neighbour's published bank (N, 6) stamped ``stamp_s`` [s], with its relayed
        team ``ages`` (N,) [s] and ``health`` (N,) codes when given.

        Raises:
            coop_estimator.consensus.ConsensusInputError: unknown / non-neighbour sender, wrong
                shape, non-finite values, stamp going backwards (the node counts and drops it).
        """
        self.bank.receive(sender, stamp_s, bank)
        if ages is not None and health is not None:
            self.team.receive(int(sender), stamp_s, ages, health)
            self._team_info = True
        self._heard.add(int(sender))

    def set_arm_status(self, ok: bool, text: str = "") -> None:
        """The bridge's view of the arm (coop_msgs/ArmStatus): an error sends the robot to FAULT."""
        self._arm_ok = bool(ok)
        self._arm_text = str(text)

    # ----------------------------------------------------------------------------- tick
    def tick(self, sample: ArmSample) -> TickResult:
        """Run one control cycle on the own arm sample (module docstring, steps 1-5).

        Raises:
            ConfigurationError: ``sample.t`` not after the previous tick, or sample arrays of the
                wrong size or non-finite (the node validates samples first, see :meth:`hold`).
        """
        pc = time.perf_counter
        t0 = pc()
        cfg = self.config
        st = [0.0] * len(STAGES)
        self.stage_s = st
        t = float(sample.t)
        dt = cfg.dt if self._last_t is None else t - self._last_t
        if not dt > 0.0:
            raise ConfigurationError("sample.t", sample.t, f"a control instant after {self._last_t!r} s")
        terms = self.model.update(sample.q, sample.qd)
        self._last_t = t
        self.counters["ticks"] += 1
        t1 = pc()
        st[0] = t1 - t0
        h_own = self._own_wrench(terms, sample)
        t2 = pc()
        st[1] = t2 - t1
        own_ok = math.isfinite(float(h_own.sum()))
        h_e = self.bank.update_checked(h_own, t) if own_ok else self.bank.estimates  # h_own finite (6,)
        t3 = pc()
        st[2] = t3 - t2
        state, reason = self._next_state(t, own_ok)
        ages, health = self.team.ages, self.team.health
        t4 = pc()
        st[3] = t4 - t3
        x_od, xd_od, xdd_od = cfg.trajectory(t - cfg.t_start)
        t5 = pc()
        st[4] = t5 - t4
        if state is not State.RUNNING:
            self._filters_live = False
            self._sync_clik(dt, sample)
            cmd = self.clik.brake(cfg.dt, reason=reason).q_dot
            t6 = pc()
            st[9] = t6 - t5
            T_ee = self._measured_pose(terms)
            x_ee = pose_vector(T_ee)
            ext = self.external.state
            x_or = ext.x if ext.initialized else x_od
            out = self._result(state, reason, self._to_command(cmd, terms.q), h_e, h_own, _ZEROS6, _ZEROS6,
                               _ZEROS6, x_od, x_or, _ZEROS6, x_ee, x_ee, T_ee, t0, ages, health)
            st[10] = pc() - t6
            return out
        if self._first_running is None:
            self._first_running = t
        warm = t - self._first_running < cfg.warmup_s
        if warm:
            self._restart_filters(x_od, xd_od, xdd_od)  # the filters follow the desired motion
        elif not self._filters_live:
            self._resume_filters(x_od, xd_od, xdd_od)
        # from here to CLIK the motions are Python floats (the stages' per-cycle paths, the same
        # operations as their public array methods); the desired motion is checked as those do
        od, xd_o, xdd_o = _six("x_od", x_od), _six("xd_od", xd_od), _six("xdd_od", xdd_od)
        x_o = self.external.reference_floats if self.external.initialized else od
        h_o, h_int = self.grasp.split_checked(rotation(x_o[3:]), h_e)              # eq 16, 17 (finite)
        t6 = pc()
        st[5] = t6 - t5
        if warm:
            x_or, xd_or, xdd_or, gamma = od, xd_o, xdd_o, _ZEROS6
        else:
            x_or, xd_or, xdd_or = self.external.step_floats(od, xd_o, xdd_o, h_o.tolist(), dt)  # eq 18-19
            gamma = self.external.last_gamma_env_hat
        t7 = pc()
        st[6] = t7 - t6
        x_di, xd_di, xdd_di = self.chain.ee_motion_floats(x_or, xd_or, xdd_or, self._phi_ee)  # eq 10
        self._phi_ee = x_di[3:]
        t8 = pc()
        st[7] = t8 - t7
        if warm:
            x_ri, xd_ri = x_di, xd_di
        else:
            x_ri, xd_ri, _ = self.internal.step_floats(x_di, xd_di, xdd_di, h_int.tolist(), dt,
                                                       self._h_int_d)                  # eq 20
        t9 = pc()
        st[8] = t9 - t8
        R_base_ref, p_base_ref, twist_base = self.base.twist_motion_floats(x_ri, xd_ri)
        self._sync_clik(dt, sample)
        q_dot = self.clik.step_floats(terms, p_base_ref, np.array(R_base_ref).reshape(3, 3), twist_base,
                                      cfg.dt).q_dot
        t10 = pc()
        st[9] = t10 - t9
        refs = np.array([x_or, xd_or, x_di, x_ri])  # the result's own read-only copies
        refs.setflags(write=False)
        out = self._result(state, reason, self._to_command(q_dot, terms.q), h_e, h_own, h_o, gamma,
                           h_int, x_od, refs[0], refs[1], refs[2], refs[3], self._measured_pose(terms), t0,
                           ages, health)
        st[10] = pc() - t10
        return out

    def hold(self, reason: str, q: np.ndarray | None = None, t: float | None = None) -> TickResult:
        """Tick on an invalid own sample: HOLD and the braking command; nothing else is updated.

        Args:
            reason: why (reported in the status).
            q: (n,) [rad] the sample's joint positions if they are valid (an ESTUN arm without a
                set-point yet then holds them); ``None`` otherwise.
            t: [s] the sample's stamp if it is valid (the published team ages refer to it).

        Returns:
            The result; its ``command`` is ``None`` on an ESTUN arm that has no set-point yet and no
            valid ``q`` (nothing safe to send).
        """
        t0 = time.perf_counter()
        self.stage_s = [0.0] * len(STAGES)
        self.counters["invalid_inputs"] += 1
        self.state, self.reason = State.HOLD, reason
        self._filters_live = False
        cmd = self.clik.brake(self.config.dt, reason=reason).q_dot
        if self.config.hardware == "estun_ethercat" and self._setpoint is None and q is None:
            command = None
        else:
            command = self._to_command(cmd, q)
        bank = self.bank.estimates
        now = t if t is not None else (self._last_t if self._last_t is not None else 0.0)
        ages, health = self.team.update(now, team_health.FAULT if not self._arm_ok else team_health.HOLD)
        x = pose_vector(self._T_world_ee)  # the references are unknown: the last measured pose
        return self._result(State.HOLD, reason, command, bank, bank[self.config.robot_id], _ZEROS6, _ZEROS6,
                            _ZEROS6, x, x, _ZEROS6, x, x, self._T_world_ee, t0, ages, health)

    # ----------------------------------------------------------------------------- parts
    def _own_wrench(self, terms: RobotTerms, sample: ArmSample) -> np.ndarray:
        """h_i (6,) [N, N m], wrench of the own end effector on the object, world, about p_i."""
        if self.observer is not None:
            return self.observer.update_from_terms(terms, sample.tau, sample.t).h_world  # new, read-only
        if sample.wrist is None:  # no new reading: hold the last one (HOLD if silent too long)
            self.counters["wrist_missing"] += 1
            return self._h_wrist
        self._last_wrist_t = float(sample.t)
        R_world_sensor = self.ft.sensor_rotation(self._R_wb @ terms.T_base_ee[:3, :3])
        if not self.ft.calibrated:
            self.ft.add_bias_sample(sample.wrist, R_world_sensor)
            return self._h_wrist
        h = np.array(self.ft.process(sample.wrist, R_world_sensor))
        h.setflags(write=False)
        self._h_wrist = h
        return h

    def _measured_pose(self, terms: RobotTerms) -> np.ndarray:
        """T_world_ee (4, 4) by forward kinematics and the nominal base (read-only)."""
        T = self.config.T_world_base @ terms.T_base_ee
        T.setflags(write=False)
        self._T_world_ee = T
        return T

    def _next_state(self, t: float, own_ok: bool) -> tuple[State, str]:
        """WAITING -> RUNNING -> HOLD / FAULT (module docstring); updates the relayed team health.

        The robot's OWN health (what it relays) comes from its own arm and inputs only; the team
        problems it learns from the relayed health (a teammate silent beyond the timeout, or not
        OK) keep it WAITING before the first RUNNING tick and send it to HOLD afterwards. Banks
        handed over without ages/health (in-process use) leave the team check off.
        """
        previous = self.state
        cfg = self.config
        missing = [j for j in self._in_neighbours if j not in self._heard]
        wrist_silent = self.ft is not None and (self._last_wrist_t is None
                                                or t - self._last_wrist_t > cfg.stale_timeout_s)
        if not self._arm_ok:
            own = team_health.FAULT
        elif self.ft is not None and not self.ft.calibrated:
            own = team_health.NOT_READY
        elif not own_ok or wrist_silent:
            own = team_health.HOLD
        else:
            own = team_health.OK
        self.team.update(t, own)
        if not self._arm_ok:
            state, reason = State.FAULT, f"arm error: {self._arm_text}" if self._arm_text else "arm error"
        elif missing:
            state, reason = State.WAITING, "waiting for robots " + ", ".join(map(str, missing))
        elif own == team_health.NOT_READY:
            state, reason = State.WAITING, f"estimating the F/T bias ({self.ft.samples_collected} samples)"
        elif not own_ok:
            state, reason = State.HOLD, "own wrench estimate is not finite"
        elif wrist_silent:
            age = math.inf if self._last_wrist_t is None else t - self._last_wrist_t
            state, reason = State.HOLD, f"no wrist F/T reading for {age * 1e3:.1f} ms"
        elif self.bank.stale_neighbours(t):
            staleness = self.bank.staleness(t)
            ages = ", ".join(f"robot {j}: {staleness.ages[j] * 1e3:.1f} ms" for j in staleness.stale)
            state, reason = State.HOLD, f"stale in-neighbours ({ages} > {cfg.stale_timeout_s * 1e3:.0f} ms)"
            if previous is not State.HOLD or not self.reason.startswith("stale"):
                self.counters["stale_events"] += 1
        else:
            problems = self.team.problems() if self._team_info else []
            if problems:
                text = ", ".join(p.describe(cfg.stale_timeout_s) for p in problems)
                if self._ever_running:
                    state, reason = State.HOLD, f"team: {text}"
                    if previous is not State.HOLD or not self.reason.startswith("team"):
                        self.counters["stale_events"] += 1
                else:
                    state, reason = State.WAITING, f"waiting for the team: {text}"
            else:
                state, reason = State.RUNNING, ""
                self._ever_running = True
        self.state, self.reason = state, reason
        return state, reason

    def _restart_filters(self, x_od: np.ndarray, xd_od: np.ndarray, xdd_od: np.ndarray) -> None:
        """(Re)start both filters at zero error on the desired motion (warm-up)."""
        self.external.reset(x_od, xd_od, xdd_od)
        x_di, xd_di, xdd_di = self.chain.ee_motion(x_od, xd_od, xdd_od, self._phi_ee)
        self.internal.reset(x_di, xd_di, xdd_di)
        self._filters_live = True

    def _resume_filters(self, x_od: np.ndarray, xd_od: np.ndarray, xdd_od: np.ndarray) -> None:
        """After HOLD / FAULT: restart each filter from its last reference, at rest (module docstring)."""
        ext, inn = self.external.state, self.internal.state
        if ext.initialized and inn.initialized and np.all(np.isfinite(ext.x)) and np.all(np.isfinite(inn.x)):
            self.external.reset(ext.x)
            self.internal.reset(inn.x)
            self._filters_live = True
        else:
            self._restart_filters(x_od, xd_od, xdd_od)

    def _sync_clik(self, dt: float, sample: ArmSample) -> None:
        """Make CLIK's previous command the one the arm actually applied.

        CLIK limits the change from its previous command over one hardware cycle, as the FCI checks
        it. When the arm reports what it applied (``sample.applied``, the Panda's dq_d), CLIK
        restarts from exactly that, with the acceleration of the previous cycle if the previous
        sample was the preceding cycle (else zero). Without it: a cycle without a command (this
        tick comes more than 1.5 periods after the previous: samples were skipped) or a command
        that came too late (``previous_command_lost``) makes the arm reuse its last applied
        command, whose acceleration is zero (hardware.py). ESTUN set-points are positions: there
        the previous velocity is the set-point difference.
        """
        applied = sample.applied
        n = self.model.n
        if applied is not None and len(applied) == 0 and self.config.hardware == "panda_fci":
            # the arm applies nothing: its control loop has not started (no command accepted yet)
            # or an error stopped it. It is at rest, whatever this controller sent meanwhile.
            self._applied_prev = None
            if np.any(self.clik.last_command):
                self.counters["lost_commands"] += 1
            self.clik.reset()
            self._applied = self.clik.last_command
            return
        if applied is not None and len(applied) == n and self.config.hardware == "panda_fci":
            v = np.array(applied, dtype=float)
            prev = self._applied_prev
            a = (v - prev[1]) / self.config.dt if prev is not None and prev[0] == sample.seq - 1 else None
            self._applied_prev = (sample.seq, v)
            if not np.array_equal(v, self.clik.last_command):
                self.counters["lost_commands"] += 1
            self.clik.reset(v, a)
            self._applied = v
            return
        self._applied_prev = None
        if sample.previous_command_lost:
            self.counters["lost_commands"] += 1
            self.clik.reset(self._applied)
        elif dt > 1.5 * self.config.dt:
            self.counters["gaps"] += 1
            self.clik.reset(self.clik.last_command)
        self._applied = self.clik.last_command

    def _to_command(self, q_dot: np.ndarray, q: np.ndarray | None) -> np.ndarray:
        """Joint velocities (FCI) or integrated absolute set-points (CiA 402 CSP) [rad/s | rad].

        Each command is applied for one hardware cycle (``config.dt``), so CLIK limits the change
        between two commands over that cycle and a set-point advances by ``q_dot * config.dt``,
        whatever the time since the previous tick."""
        dt = self.config.dt
        if not math.isfinite(sum(q_dot.tolist())):  # defence in depth: CLIK never returns NaN
            q_dot = np.zeros(self.model.n)
        if self.config.hardware == "panda_fci":
            return np.array(q_dot, dtype=float)
        if self._setpoint is None:
            self._setpoint = np.array(q, dtype=float)
        self._setpoint = self._setpoint + np.asarray(q_dot) * dt
        return self._setpoint.copy()

    def _result(self, state: State, reason: str, command: np.ndarray | None, h_e: np.ndarray, h_own: np.ndarray,
                h_o: np.ndarray, gamma: np.ndarray, h_int: np.ndarray, x_od: np.ndarray, x_or: np.ndarray,
                xd_or: np.ndarray, x_di: np.ndarray, x_ri: np.ndarray, T_ee: np.ndarray, t0: float,
                ages: np.ndarray, health: np.ndarray) -> TickResult:
        return TickResult(state, reason, command, h_e, h_own, h_o, gamma, h_int, x_od, x_or, xd_or, x_di, x_ri,
                          T_ee, time.perf_counter() - t0, ages, health)
