"""One robot's decentralized controller (seed 001, Fig. 1), without ROS: the whole control tick.

Per tick of robot i, at the control instant t of its own arm sample (section VI):

1. own wrench h_i: momentum observer on tau_J (Panda) or the wrist F/T sensor (industrial arm),
2. the bank of N-1 consensus estimators ^i h_k (eq 11), merged with the in-neighbours' banks the
   node has handed to :meth:`CooperativeController.receive_bank`, gives ^i h_e (eq 15): this is
   what robot i publishes for its out-neighbours,
3. ^i h_o = G ^i h_e (eq 16) and the own internal part ^i h_Ii = Gamma_i V V^+ ^i h_e (eq 17), the
   grasp matrix built on the virtual sticks of the current object reference,
4. external admittance (eq 18-19) -> object reference x_or, closed chain (eq 10) -> x_di,
   internal admittance (eq 20) -> end-effector reference x_ri,
5. CLIK in the robot's own base frame (the reference is moved with the NOMINAL calibration
   T_world_base, as on a real cell) -> joint velocities within the arm's limits.

States (issue 5): WAITING until the own arm and every in-neighbour has been heard; RUNNING;
HOLD when an in-neighbour is stale beyond the timeout or an own input is invalid; FAULT while the
arm reports an error. Outside RUNNING the command is CLIK's limited braking toward zero velocity
(a real arm reflexes on an instantaneous stop, so "zero velocity" is reached within the
acceleration and jerk limits). When RUNNING resumes, the filters restart from the current
references. The first ``warmup_s`` seconds of RUNNING pass the desired trajectory through both
filters while the observers converge (their residuals start at zero, as on a real arm).

Everything here is deterministic: the same inputs in the same order give bitwise the same
outputs, which is what the offline replay (``coop-bag replay-node``) relies on.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Callable

import numpy as np

from coop_admittance.adaptive_damping import AdaptiveDamping, AdaptiveDampingConfig, ConstantDamping
from coop_admittance.admittance import (ExternalAdmittance, ExternalAdmittanceConfig, InternalAdmittance,
                                        InternalAdmittanceConfig)
from coop_admittance.clik import Clik, ClikConfig
from coop_admittance.closed_chain import ClosedChain
from coop_admittance.euler import Motion
from coop_admittance.frames import BaseFrame
from coop_admittance.object_model import ObjectModel
from coop_estimator.consensus import ConsensusBank
from coop_estimator.errors import ConfigurationError
from coop_estimator.ft_sensor import FTProcessor, FTSensorConfig
from coop_estimator.graph import CommunicationGraph
from coop_estimator.grasp import Grasp
from coop_estimator.momentum_observer import MomentumObserver, MomentumObserverConfig
from coop_estimator.robot_model import RobotModel
from coop_estimator.spatial import pose_vector, rpy_to_matrix
from coop_estimator.validation import as_int_in_range, as_positive, as_transform, as_vector

HARDWARE = ("panda_fci", "estun_ethercat")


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
        stale_timeout_s: [s] an in-neighbour older than this sends the robot to HOLD.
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
        object.__setattr__(self, "k0", as_positive("k0", self.k0))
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
        wrist: (6,) [N, N m] raw wrist F/T reading (sensor frame, about its origin) or ``None``.
    """

    t: float
    seq: int
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    wrist: np.ndarray | None = None


@dataclass(frozen=True)
class TickResult:
    """What one tick produces (arrays are owned by the result; world frame unless named).

    Attributes:
        state, reason: controller state after the tick and why (``""`` when RUNNING).
        command: (n,) joint velocities [rad/s] (Panda) or absolute joint set-points [rad] (ESTUN).
        bank: (N, 6) [N, N m] ^i h_e (eq 15) to publish; row i is the own measurement.
        h_own, h_o, gamma_env, h_int: own wrench, ^i h_o (eq 16), estimated environment wrench on
            the external filter's input (generalized, before the dead-zone), ^i h_Ii (eq 17).
        x_od, x_or, xd_or, x_di, x_ri: (6,) desired / reference object pose, reference object
            velocity, closed-chain and internal-filter end-effector poses.
        x_ee: (6,) measured end-effector pose (forward kinematics, nominal base).
        compute_s: [s] wall time of the tick.
    """

    state: State
    reason: str
    command: np.ndarray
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
    x_ee: np.ndarray
    compute_s: float


class CooperativeController:
    """Robot i's estimator-controller chain (module docstring). Not thread-safe: one tick at a time."""

    def __init__(self, config: ControllerConfig) -> None:
        self.config = config
        cfg = config
        self.model = RobotModel.from_name(cfg.model)
        self.base = BaseFrame(cfg.T_world_base)
        self._R_wb = cfg.T_world_base[:3, :3].copy()
        self.bank = ConsensusBank.from_graph(cfg.graph, cfg.robot_id, cfg.k0, cfg.dt,
                                             stale_timeout_s=cfg.stale_timeout_s)
        self.observer = (MomentumObserver(self.model, cfg.observer, self._R_wb)
                         if cfg.hardware == "panda_fci" else None)
        self.ft = FTProcessor(cfg.ft) if cfg.ft is not None else None
        if self.ft is not None and cfg.ft_bias is not None:
            self.ft.set_bias(cfg.ft_bias)
        ext_law = AdaptiveDamping(cfg.adaptive) if cfg.adaptive else ConstantDamping()
        int_law = AdaptiveDamping(cfg.adaptive) if cfg.adaptive else ConstantDamping()
        self.external = ExternalAdmittance(cfg.external, cfg.obj, ext_law)
        self.internal = InternalAdmittance(cfg.internal, int_law)
        self.chains = tuple(ClosedChain(T) for T in cfg.T_obj_ee)
        self._p_obj_ee = np.array([T[:3, 3] for T in cfg.T_obj_ee])  # (N, 3) virtual sticks in obj axes
        self.clik = Clik.from_model(self.model, cfg.clik)
        self.state = State.WAITING
        self.reason = "waiting for the own arm"
        self._heard: set[int] = set()
        self._arm_ok = True
        self._arm_text = ""
        self._last_t: float | None = None
        self._running_since: float | None = None
        self._filters_live = False
        self._phi_ee: np.ndarray | None = None
        self._x_ee: np.ndarray | None = None
        self._setpoint: np.ndarray | None = None
        self.counters = {"stale_events": 0, "invalid_inputs": 0, "ticks": 0}

    # ----------------------------------------------------------------------------- inputs
    def receive_bank(self, sender: int, stamp_s: float, bank: np.ndarray) -> None:
        """Merge an in-neighbour's published bank (N, 6) stamped ``stamp_s`` [s].

        Raises:
            coop_estimator.consensus.ConsensusInputError: unknown / non-neighbour sender, wrong
                shape, non-finite values, stamp going backwards (the node counts and drops it).
        """
        self.bank.receive(sender, stamp_s, bank)
        self._heard.add(sender)

    def set_arm_status(self, ok: bool, text: str = "") -> None:
        """The bridge's view of the arm (coop_msgs/ArmStatus): an error sends the robot to FAULT."""
        self._arm_ok = bool(ok)
        self._arm_text = text

    # ----------------------------------------------------------------------------- tick
    def tick(self, sample: ArmSample) -> TickResult:
        """Run one control cycle on the own arm sample (module docstring, steps 1-5)."""
        t0 = time.perf_counter()
        cfg = self.config
        dt = cfg.dt if self._last_t is None else sample.t - self._last_t
        if not dt > 0.0:
            raise ConfigurationError("sample.t", sample.t, f"a control instant after {self._last_t!r} s")
        self._last_t = sample.t
        self.counters["ticks"] += 1
        terms = self.model.update(sample.q, sample.qd)
        h_own = self._own_wrench(terms, sample)
        h_e = self.bank.update(h_own, sample.t)
        state, reason = self._next_state(sample.t, h_own)
        x_ee = pose_vector(cfg.T_world_base @ terms.T_base_ee, self._x_ee)
        self._x_ee = x_ee
        x_od, xd_od, xdd_od = cfg.trajectory(sample.t - cfg.t_start)
        if state is not State.RUNNING:
            self._filters_live = False
            cmd = self.clik.brake(dt, reason=reason).q_dot
            zeros = np.zeros(6)
            return self._result(state, reason, self._to_command(cmd, sample.q, dt), h_e, h_own, zeros, zeros,
                                zeros, x_od, self.external.state.x if self.external.state.initialized else x_od,
                                zeros, x_ee, x_ee, x_ee, t0)
        warm = self._running_since is None or sample.t - self._running_since < cfg.warmup_s
        if warm or not self._filters_live:
            self._restart_filters(x_od, xd_od, xdd_od)   # the filters follow the desired motion
        ext = self.external.state
        grasp = self._grasp(ext.x if ext.initialized else x_od)
        h_o = grasp.object_wrench(h_e)                                             # eq 16
        h_int = grasp.own_internal(h_e, cfg.robot_id)                              # eq 17
        if warm:
            x_or, xd_or, xdd_or, gamma = x_od, xd_od, xdd_od, np.zeros(6)
        else:
            x_or, xd_or, xdd_or = self.external.step(x_od, xd_od, xdd_od, h_o, dt)  # eq 18-19
            gamma = self.external.last_gamma_env_hat
        x_di, xd_di, xdd_di = self.chains[cfg.robot_id].ee_motion(x_or, xd_or, xdd_or, self._phi_ee)  # eq 10
        self._phi_ee = x_di[3:].copy()
        if warm:
            x_ri, xd_ri = x_di, xd_di
        else:
            x_ri, xd_ri, _ = self.internal.step(x_di, xd_di, xdd_di, h_int, dt, cfg.internal_wrench_desired)  # eq 20
        T_base_ref, twist_base = self.base.twist_motion_to_base(x_ri, xd_ri)
        clik = self.clik.step_terms(terms, T_base_ref, twist_base, dt)
        return self._result(state, reason, self._to_command(clik.q_dot, sample.q, dt), h_e, h_own, h_o, gamma,
                            h_int, x_od, x_or, xd_or, x_di, x_ri, x_ee, t0)

    # ----------------------------------------------------------------------------- parts
    def _own_wrench(self, terms, sample: ArmSample) -> np.ndarray:
        """h_i (6,) [N, N m], wrench of the own end effector on the object, world, about p_i."""
        if self.observer is not None:
            return np.array(self.observer.update_from_terms(terms, sample.tau, sample.t).h_world)
        R_world_ee = self._R_wb @ terms.T_base_ee[:3, :3]
        R_world_sensor = self.ft.sensor_rotation(R_world_ee)
        if sample.wrist is None:
            return np.zeros(6)
        if not self.ft.calibrated:
            self.ft.add_bias_sample(sample.wrist, R_world_sensor)
            return np.zeros(6)
        return self.ft.process(sample.wrist, R_world_sensor)

    def _grasp(self, x_o: np.ndarray) -> Grasp:
        """Grasp matrix (eq 4-5) on the virtual sticks r_k = R_o p_obj_ee_k of the object pose x_o."""
        r = self._p_obj_ee @ rpy_to_matrix(x_o[3:]).T
        return Grasp(r)

    def _next_state(self, t: float, h_own: np.ndarray) -> tuple[State, str]:
        """WAITING -> RUNNING -> HOLD / FAULT (module docstring)."""
        previous = self.state
        missing = [j for j in self.config.in_neighbours if j not in self._heard]
        staleness = self.bank.staleness(t)
        if not self._arm_ok:
            state, reason = State.FAULT, f"arm error: {self._arm_text}" if self._arm_text else "arm error"
        elif missing:
            state, reason = State.WAITING, "waiting for robots " + ", ".join(map(str, missing))
        elif self.ft is not None and not self.ft.calibrated:
            state, reason = State.WAITING, f"estimating the F/T bias ({self.ft.samples_collected} samples)"
        elif not np.all(np.isfinite(h_own)):
            state, reason = State.HOLD, "own wrench estimate is not finite"
        elif staleness.stale:
            ages = ", ".join(f"robot {j}: {staleness.ages[j] * 1e3:.1f} ms" for j in staleness.stale)
            state, reason = State.HOLD, f"stale in-neighbours ({ages} > {self.config.stale_timeout_s * 1e3:.0f} ms)"
            if previous is not State.HOLD:
                self.counters["stale_events"] += 1
        else:
            state, reason = State.RUNNING, ""
        if state is State.RUNNING and previous is not State.RUNNING:
            self._running_since = t
        self.state, self.reason = state, reason
        return state, reason

    def hold(self, sample: ArmSample, reason: str) -> TickResult:
        """Tick on an invalid own sample: HOLD, braking command, nothing else updated."""
        t0 = time.perf_counter()
        self.counters["invalid_inputs"] += 1
        dt = self.config.dt
        self.state, self.reason = State.HOLD, reason
        self._filters_live = False
        cmd = self.clik.brake(dt, reason=reason).q_dot
        zeros = np.zeros(6)
        q = self._setpoint if self._setpoint is not None else np.zeros(self.model.n)
        return self._result(State.HOLD, reason, self._to_command(cmd, q, dt), self.bank.estimates, zeros,
                            zeros, zeros, zeros, zeros, zeros, zeros, zeros, zeros, zeros, t0)

    def _restart_filters(self, x_od: np.ndarray, xd_od: np.ndarray, xdd_od: np.ndarray) -> None:
        """(Re)start both filters at zero error on the desired motion (warm-up, or after HOLD/FAULT)."""
        self.external.reset(x_od, xd_od, xdd_od)
        x_di, xd_di, xdd_di = self.chains[self.config.robot_id].ee_motion(x_od, xd_od, xdd_od, self._phi_ee)
        self.internal.reset(x_di, xd_di, xdd_di)
        self._filters_live = True

    def _to_command(self, q_dot: np.ndarray, q: np.ndarray, dt: float) -> np.ndarray:
        """Joint velocities (FCI) or integrated absolute set-points (CiA 402 CSP) [rad/s | rad]."""
        if self.config.hardware == "panda_fci":
            return np.asarray(q_dot, dtype=float)
        if self._setpoint is None:
            self._setpoint = np.array(q, dtype=float)
        self._setpoint = self._setpoint + np.asarray(q_dot) * dt
        return self._setpoint.copy()

    def _result(self, state: State, reason: str, command: np.ndarray, h_e: np.ndarray, h_own: np.ndarray,
                h_o: np.ndarray, gamma: np.ndarray, h_int: np.ndarray, x_od: np.ndarray, x_or: np.ndarray,
                xd_or: np.ndarray, x_di: np.ndarray, x_ri: np.ndarray, x_ee: np.ndarray, t0: float) -> TickResult:
        if not np.all(np.isfinite(command)):  # defence in depth: CLIK never returns NaN
            command = np.zeros_like(command) if self.config.hardware == "panda_fci" else self._setpoint.copy()
        return TickResult(state, reason, command, np.array(h_e), np.asarray(h_own), np.asarray(h_o),
                          np.asarray(gamma), np.asarray(h_int), np.asarray(x_od), np.asarray(x_or),
                          np.asarray(xd_or), np.asarray(x_di), np.asarray(x_ri), np.asarray(x_ee),
                          time.perf_counter() - t0)

