"""Seed 001's decentralized admittance law (Fig. 1): external admittance, closed chain, internal
admittance, CLIK; joint velocities out.

Per RUNNING tick of robot i, given the collective estimate ^i h_e (seed 001 eq 15):

1. ^i h_o = G ^i h_e (eq 16) and the own internal part ^i h_Ii = Gamma_i V V^+ ^i h_e (eq 17), the
   grasp matrix on the virtual sticks of the current object reference (r_k = R_or p_k, the grasp
   offsets turned with the reference; coop_estimator.grasp.ObjectGrasp),
2. external admittance (eq 18-19) -> object reference x_or, closed chain (eq 10) -> x_di,
   internal admittance (eq 20) -> end-effector reference x_ri,
3. CLIK in the robot's own base frame (the reference is moved with the NOMINAL calibration
   T_world_base, as on a real cell) -> joint velocities within the arm's limits.

With ``adaptive`` set, both filters adapt their damping on line (seed 000 eq 22-24); a desired
internal wrench (seed 000 eq 20) shifts the internal filter's input.

Filters. The first ``warmup_s`` seconds after the FIRST RUNNING tick pass the desired trajectory
through both filters while the observers converge (their residuals start at zero, as on a real
arm). When RUNNING resumes after a brake (HOLD, FAULT), both filters restart from their last
references, at rest (the arm braked there): the reference does not jump onto the desired
trajectory, which has moved on meanwhile; the admittance dynamics (eq 19, 20) bring it back. A
filter that is switched off passes the desired motion through, so in the positional case the
reference does jump (within CLIK's limits).

Outside RUNNING the command is CLIK's limited braking toward zero velocity (a real arm reflexes
on an instantaneous stop, so "zero velocity" is reached within the acceleration and jerk limits).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from coop_admittance.adaptive_damping import AdaptiveDamping, AdaptiveDampingConfig, ConstantDamping
from coop_admittance.admittance import (ExternalAdmittance, ExternalAdmittanceConfig, InternalAdmittance,
                                        InternalAdmittanceConfig)
from coop_admittance.clik import Clik, ClikConfig
from coop_admittance.closed_chain import ClosedChain
from coop_admittance.euler import rotation
from coop_admittance.frames import BaseFrame
from coop_admittance.laws.base import LawContext, LawInput, LawOutput, as_floats
from coop_admittance.records import ZEROS6, ArmSample, CommandKind
from coop_admittance.startup import StartupBlend
from coop_estimator.errors import ConfigurationError
from coop_estimator.grasp import ObjectGrasp
from coop_estimator.spatial import pose_vector
from coop_estimator.validation import as_positive, as_vector


@dataclass(frozen=True)
class AdmittanceLawConfig:
    """Gains and switches of the admittance law. Validated on construction.

    Attributes:
        external, internal: filter gains, dead-zones and switches (eq 18, 20).
        adaptive: seed 000's adaptive damping for both filters, or ``None`` (constant damping).
        internal_wrench_desired: (6,) desired internal wrench on the object (seed 000), or ``None`` (0).
        clik: CLIK gains.
        warmup_s: [s] filters pass the desired motion through for this long after RUNNING starts.
        ramp_s: [s] start-up blend (:mod:`coop_admittance.startup`): the end-effector reference holds
            the measured pose during the warm-up and moves to the closed chain's over ramp_s once
            the filters are live; 0: the closed chain's from the first tick (seed 001's start).
        split_lever_m: l [m] of the external / internal split (eq 17): 1 = Moore-Penrose (seed
            001), else seed 000's weighted right inverse with A_k = diag(1, 1, 1, l^2, l^2, l^2)
            (coop_estimator.grasp.ObjectGrasp).
    """

    external: ExternalAdmittanceConfig = field(default_factory=lambda: ExternalAdmittanceConfig.seed001())
    internal: InternalAdmittanceConfig = field(default_factory=lambda: InternalAdmittanceConfig.seed001())
    adaptive: AdaptiveDampingConfig | None = None
    internal_wrench_desired: np.ndarray | None = None
    clik: ClikConfig = field(default_factory=ClikConfig)
    warmup_s: float = 0.25
    ramp_s: float = 0.0
    split_lever_m: float = 1.0

    @property
    def live_after_s(self) -> float:
        """[s] after the first RUNNING tick, the filters go live (the start-up before that)."""
        return self.warmup_s

    def __post_init__(self) -> None:
        object.__setattr__(self, "warmup_s", as_positive("warmup_s", self.warmup_s, allow_zero=True))
        object.__setattr__(self, "ramp_s", as_positive("ramp_s", self.ramp_s, allow_zero=True))
        if self.internal_wrench_desired is not None:
            object.__setattr__(self, "internal_wrench_desired",
                               as_vector("internal_wrench_desired", self.internal_wrench_desired, 6, freeze=True))


def _six(name: str, value: object) -> list[float]:
    """A (6,) motion of the desired trajectory as six Python floats (shape checked as the filters'
    ``step`` does; finiteness is checked where the floats are used)."""
    if type(value) is np.ndarray and value.shape == (6,) and value.dtype == np.float64:
        return value.tolist()
    return as_vector(name, value, 6).tolist()


class AdmittanceLaw:
    """Seed 001's law (module docstring). Not thread-safe: one tick at a time.

    Attributes:
        external, internal: the two admittance filters; chain: the closed chain of this end
        effector; grasp: the grasp decomposition; clik: the inverse kinematics.
    """

    NAME = "admittance"
    STAGES = ("trajectory", "grasp", "external", "closed_chain", "internal", "clik")
    STATE_NAMES: tuple[str, ...] = ()
    command_kind = CommandKind.VELOCITY

    def __init__(self, config: AdmittanceLawConfig, context: LawContext) -> None:
        self.config = config
        self.context = context
        task = context.task
        ext_law = AdaptiveDamping(config.adaptive) if config.adaptive else ConstantDamping()
        int_law = AdaptiveDamping(config.adaptive) if config.adaptive else ConstantDamping()
        self.external = ExternalAdmittance(config.external, task.obj, ext_law)
        self.internal = InternalAdmittance(config.internal, int_law)
        self.chain = ClosedChain(task.T_obj_ee[context.robot_id])
        p_obj_ee = np.array([T[:3, 3] for T in task.T_obj_ee])  # (N, 3) virtual sticks in obj axes
        self.grasp = ObjectGrasp(p_obj_ee, context.robot_id, config.split_lever_m)
        self.clik = Clik.from_model(context.model, config.clik)
        self.base = BaseFrame(context.T_world_base)
        self._velocity_arm = context.hardware_kind is CommandKind.VELOCITY
        self._counters = context.counters
        self._counters.update(gaps=0, lost_commands=0)
        self._first_running: float | None = None
        self._filters_live = False
        self._phi_ee: tuple[float, float, float] | None = None  # phi of the last x_di (branch reference)
        self._applied = np.zeros(context.model.n)  # the last command the arm applied, as far as known
        self._applied_prev: tuple[int, list[float]] | None = None  # (seq, applied) of the previous sample
        wd = config.internal_wrench_desired
        self._h_int_d = None if wd is None else wd.tolist()
        self._blend = StartupBlend(config.ramp_s) if config.ramp_s > 0.0 else None

    # ----------------------------------------------------------------------------- ticks
    def run(self, inp: LawInput, st: list[float], at: int) -> LawOutput:
        """A RUNNING tick (module docstring, steps 1-3)."""
        pc = time.perf_counter
        t0 = pc()
        cfg, task = self.config, self.context.task
        t, dt = inp.t, inp.dt
        x_od, xd_od, xdd_od = task.trajectory(t - task.t_start)
        t1 = pc()
        st[at] = t1 - t0
        if self._first_running is None:
            self._first_running = t
            if self._blend is not None:  # the start-up offset: measured pose - closed chain (startup.py)
                self._blend.anchor(pose_vector(inp.T_world_ee), self.chain.ee_motion(x_od, xd_od, xdd_od, self._phi_ee)[0])
        since_live = t - self._first_running - cfg.warmup_s
        warm = since_live < 0.0
        if warm:
            self._restart_filters(x_od, xd_od, xdd_od, since_live)  # the filters follow the desired motion
        elif not self._filters_live:
            self._resume_filters(x_od, xd_od, xdd_od, since_live)
        # from here to CLIK the motions are Python floats (the stages' per-cycle paths, the same
        # operations as their public array methods); the desired motion is checked as those do
        od, xd_o, xdd_o = _six("x_od", x_od), _six("xd_od", xd_od), _six("xdd_od", xdd_od)
        x_o = self.external.reference_floats if self.external.initialized else od
        h_o, h_int = self.grasp.split_checked(rotation(x_o[3:]), inp.h_e)          # eq 16, 17 (finite)
        t2 = pc()
        st[at + 1] = t2 - t1
        if warm:
            x_or, xd_or, xdd_or, gamma = od, xd_o, xdd_o, ZEROS6
        else:
            x_or, xd_or, xdd_or = self.external.step_floats(od, xd_o, xdd_o, h_o.tolist(), dt)  # eq 18-19
            gamma = self.external.last_gamma_env_hat
        t3 = pc()
        st[at + 2] = t3 - t2
        x_di, xd_di, xdd_di = self.chain.ee_motion_floats(x_or, xd_or, xdd_or, self._phi_ee)  # eq 10
        self._phi_ee = x_di[3:]
        if self._blend is not None:
            x_di, xd_di, xdd_di = self._blend.apply(since_live, x_di, xd_di, xdd_di)  # start-up blend
        t4 = pc()
        st[at + 3] = t4 - t3
        if warm:
            x_ri, xd_ri = x_di, xd_di
        else:
            x_ri, xd_ri, _ = self.internal.step_floats(x_di, xd_di, xdd_di, h_int.tolist(), dt,
                                                       self._h_int_d)                  # eq 20
        t5 = pc()
        st[at + 4] = t5 - t4
        R_base_ref, p_base_ref, twist_base = self.base.twist_motion_floats(x_ri, xd_ri)
        self._sync_clik(dt, inp.sample)
        q_dot = self.clik.step_floats(inp.terms, p_base_ref, np.array(R_base_ref).reshape(3, 3), twist_base,
                                      self.context.dt).q_dot
        st[at + 5] = pc() - t5
        refs = np.array([x_or, xd_or, x_di, x_ri])  # the output's own read-only copies
        refs.setflags(write=False)
        return LawOutput(q_dot, h_o, gamma, h_int, x_od, refs[0], refs[1], refs[2], refs[3])

    def brake(self, inp: LawInput, reason: str, st: list[float], at: int) -> LawOutput:
        """A tick outside RUNNING with a valid sample: CLIK's limited braking toward rest."""
        pc = time.perf_counter
        t0 = pc()
        task = self.context.task
        x_od = task.trajectory(inp.t - task.t_start).x
        t1 = pc()
        st[at] = t1 - t0
        self._filters_live = False
        self._sync_clik(inp.dt, inp.sample)
        cmd = self.clik.brake(self.context.dt, reason=reason).q_dot
        st[at + 5] = pc() - t1
        x_ee = pose_vector(inp.T_world_ee)
        ext = self.external.state
        x_or = ext.x if ext.initialized else x_od
        return LawOutput(cmd, ZEROS6, ZEROS6, ZEROS6, x_od, x_or, ZEROS6, x_ee, x_ee)

    #: configuration fields :meth:`reconfigure` applies while running (the others need a restart)
    LIVE_FIELDS = ("external", "internal", "internal_wrench_desired")

    def reconfigure(self, config: AdmittanceLawConfig) -> None:
        """Apply ``config`` from the next tick on (call it between two ticks only).

        Filter gains, dead-zones and switches go to the two filters (``reconfigure``: the state is
        kept, a switched-on filter starts at zero error), the desired internal wrench to the next
        internal step. CLIK, the adaptive damping and the warm-up are built once: a configuration
        that changes them is refused (a restart applies it).

        Raises:
            ConfigurationError: not an AdmittanceLawConfig, or a change outside :data:`LIVE_FIELDS`.
        """
        if not isinstance(config, AdmittanceLawConfig):
            raise ConfigurationError("law_config", type(config).__name__, "an AdmittanceLawConfig")
        for name in ("clik", "adaptive", "warmup_s"):
            if not _same(getattr(config, name), getattr(self.config, name)):
                raise ConfigurationError(f"law_config.{name}", getattr(config, name),
                                         f"the running value {getattr(self.config, name)!r} "
                                         "(it takes effect at start only)")
        self.external.reconfigure(config.external)
        self.internal.reconfigure(config.internal)
        wd = config.internal_wrench_desired
        self._h_int_d = None if wd is None else wd.tolist()
        self.config = config

    def hold(self, reason: str) -> np.ndarray:
        """A tick on an invalid own sample: CLIK's braking from the last command (nothing else changes)."""
        self._filters_live = False
        return self.clik.brake(self.context.dt, reason=reason).q_dot

    # ----------------------------------------------------------------------------- parts
    def _restart_filters(self, x_od: np.ndarray, xd_od: np.ndarray, xdd_od: np.ndarray,
                         since_live: float = -1.0) -> None:
        """(Re)start both filters at zero error on the desired motion (warm-up; with the start-up
        blend, the internal one on the blended reference)."""
        self.external.reset(x_od, xd_od, xdd_od)
        x_di, xd_di, xdd_di = self.chain.ee_motion(x_od, xd_od, xdd_od, self._phi_ee)
        if self._blend is not None:
            x_di, xd_di, xdd_di = (np.array(v) for v in self._blend.apply(since_live, x_di, xd_di, xdd_di))
        self.internal.reset(x_di, xd_di, xdd_di)
        self._filters_live = True

    def _resume_filters(self, x_od: np.ndarray, xd_od: np.ndarray, xdd_od: np.ndarray,
                        since_live: float = 0.0) -> None:
        """After a brake: restart each filter from its last reference, at rest (module docstring)."""
        ext, inn = self.external.state, self.internal.state
        if ext.initialized and inn.initialized and np.all(np.isfinite(ext.x)) and np.all(np.isfinite(inn.x)):
            self.external.reset(ext.x)
            self.internal.reset(inn.x)
            self._filters_live = True
        else:
            self._restart_filters(x_od, xd_od, xdd_od, since_live)

    def _sync_clik(self, dt: float, sample: ArmSample) -> None:
        """Make CLIK's previous command the one the arm actually applied.

        CLIK limits the change from its previous command over one hardware cycle, as the FCI checks
        it. When a velocity arm reports what it applied (``sample.applied``, the Panda's dq_d), CLIK
        restarts from exactly that, with the acceleration of the previous cycle if the previous
        sample was the preceding cycle (else zero). Without it: a cycle without a command (this
        tick comes more than 1.5 periods after the previous: samples were skipped) or a command
        that came too late (``previous_command_lost``) makes the arm reuse its last applied
        command, whose acceleration is zero (coop_sim_bridge/hardware.py). On a set-point arm the
        applied command is a position: the previous velocity is then the set-point difference.
        """
        applied = sample.applied
        n = self.context.model.n
        counters = self._counters
        if applied is not None and len(applied) == 0 and self._velocity_arm:
            # the arm applies nothing: its control loop has not started (no command accepted yet)
            # or an error stopped it. It is at rest, whatever this controller sent meanwhile.
            self._applied_prev = None
            if np.any(self.clik.last_command):
                counters["lost_commands"] += 1
            self.clik.reset()
            self._applied = self.clik.last_command
            return
        if applied is not None and len(applied) == n and self._velocity_arm:
            v = as_floats(applied)
            prev = self._applied_prev
            if prev is not None and prev[0] == sample.seq - 1:
                dt_hw = self.context.dt
                a = [(x - p) / dt_hw for x, p in zip(v, prev[1])]
            else:
                a = None
            self._applied_prev = (sample.seq, v)
            if v != self.clik.last_command_floats:
                counters["lost_commands"] += 1
            self.clik.restart(v, a)
            self._applied = v
            return
        self._applied_prev = None
        if sample.previous_command_lost:
            counters["lost_commands"] += 1
            self.clik.reset(self._applied)
        elif dt > 1.5 * self.context.dt:
            counters["gaps"] += 1
            self.clik.reset(self.clik.last_command)
        self._applied = self.clik.last_command



def _same(a: object, b: object) -> bool:
    """Equal configurations: dataclasses field by field, arrays element by element."""
    if a is b:
        return True
    if hasattr(a, "__dataclass_fields__") and type(a) is type(b):
        return all(_same(getattr(a, f), getattr(b, f)) for f in a.__dataclass_fields__)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.shape(a) == np.shape(b) and bool(np.array_equal(a, b))
    return a == b
