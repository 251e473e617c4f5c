"""Seed 000's symmetrical adaptive variable admittance (sec. 3-4, Fig. 5): joint velocities out.

Per RUNNING tick of robot i, with the collective estimate ^i h_e of the team's wrenches (seed 001
eq 15; on an industrial arm every h_k is a wrist F/T measurement):

1. Load distribution (eq 10-21, :mod:`coop_estimator.load_distribution`) on the virtual sticks of
   the object reference: the measured object wrench ``h_m = W h_e``, robot i's measured internal
   part ``h_Ir = [(I - W^+ W) h_e]_i`` with the non-squeezing ``W^+`` (eq 13-16, 21); the desired
   object wrench ``h_md`` of the desired motion (eq 10) and robot i's desired internal wrench
   ``h_Id = [V h_i]_i`` (eq 18, 20; ``h_i`` is given in object axes and turns with the object).
2. External admittance (eq 22, 24) on the object reference, driven by what the environment does
   to the object, ``h_md - h_m`` (= ``h_Er1 + h_Er2 - h_Ed`` of eq 22 in the sensors' sign: a
   wrist sensor measures the object's wrench on the robot, ``-h_k``).
3. Closed chain (eq 2-3; seed 001 eq 10) -> robot i's desired end-effector motion x_di.
4. Internal admittance (eq 23, 24) on the end-effector reference, driven by ``h_Id - h_Ir``
   (``h_Iri - h_Idi`` of eq 23 in the sensors' sign: pushing harder than desired moves the end
   effector back).
5. CLIK in the robot's base frame (the reference moved with the NOMINAL calibration) -> joint
   velocities; on a CSP arm the command interface integrates them into set-points.

Both admittances are :class:`coop_admittance.adaptive_damping.VariableAdmittance` (eq 24 per
axis, Phi of eq 22-23, damping bounded), with ``adaptive`` off in the constant-admittance
baseline. Wrench terms enter the filters as generalized forces ``T_A(phi)^T h`` (the moment rows
matter only on axes that are not rigid; seed 000's rotational axes are rigid, M = B = 0).

``law_state`` (``STATE_NAMES``): the adapted dampings B(t) of the external then the internal
filter, six axes each [N s/m, N m s/rad], published in ControllerStatus.law_state.

Warm-up, brake and resume as in seed 001's law (:mod:`.admittance`): the first ``warmup_s`` of
RUNNING pass the desired motion through (the wrist sensors' bias is estimated before, in
WAITING); after a brake each filter restarts at rest from its last reference.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from coop_admittance.adaptive_damping import AdaptiveDampingConfig, VariableAdmittance
from coop_admittance.clik import Clik, ClikConfig
from coop_admittance.closed_chain import ClosedChain
from coop_admittance.euler import T, generalized_to_twist, generalized_to_twist_acc, rotation
from coop_admittance.frames import BaseFrame
from coop_admittance.laws.base import LawContext, LawInput, LawOutput, as_floats
from coop_admittance.records import ZEROS6, ArmSample, CommandKind
from coop_estimator.errors import ConfigurationError
from coop_estimator.load_distribution import LoadDistribution, desired_object_wrench
from coop_estimator.spatial import pose_vector
from coop_estimator.validation import as_positive, as_vector, frozen

#: seed 000 sec. 5.2: M = M_I = diag(1, 1, 1, 0, 0, 0), initial B = B_I = diag(60, 60, 60, 0, 0, 0),
#: dampings up to diag(100, 100, 100, 0, 0, 0), K = K_I = 0
SEED000_M = (1.0, 1.0, 1.0, 0.0, 0.0, 0.0)
SEED000_B = (60.0, 60.0, 60.0, 0.0, 0.0, 0.0)
SEED000_B_MAX = (100.0, 100.0, 100.0, 0.0, 0.0, 0.0)
AXES = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class FilterGains:
    """One admittance of eq 22/23, diagonals as (6,) [kg | kg m^2], [N s/m | N m s/rad],
    [N/m | N m/rad]; B_min, B_max: the bounds of the variable damping (B_min <= B <= B_max on
    admittance axes); enabled: False passes the desired motion through; lowpass_hz [Hz] >= 0: a
    first-order low-pass on the filter's wrench input (0: none; used by the external filter)."""

    M: np.ndarray = field(default_factory=lambda: frozen(SEED000_M))
    B: np.ndarray = field(default_factory=lambda: frozen(SEED000_B))
    K: np.ndarray = field(default_factory=lambda: frozen(np.zeros(6)))
    B_min: np.ndarray = field(default_factory=lambda: frozen(SEED000_B))
    B_max: np.ndarray = field(default_factory=lambda: frozen(SEED000_B_MAX))
    enabled: bool = True
    lowpass_hz: float = 0.0

    def __post_init__(self) -> None:
        for name in ("M", "B", "K", "B_min", "B_max"):
            object.__setattr__(self, name, as_vector(name, getattr(self, name), 6, freeze=True))
        object.__setattr__(self, "lowpass_hz", as_positive("lowpass_hz", self.lowpass_hz, allow_zero=True))
        if not isinstance(self.enabled, bool):
            raise ConfigurationError("enabled", self.enabled, "a bool")
        self.filter(None, adaptive=False)  # validates M, B, K and the bounds together

    def filter(self, config: AdaptiveDampingConfig | None, adaptive: bool) -> VariableAdmittance:
        """A new :class:`VariableAdmittance` with these gains."""
        return VariableAdmittance(self.M, self.B, config, K=self.K, bounds=(self.B_min, self.B_max),
                                  adaptive=adaptive)


@dataclass(frozen=True)
class VariableAdmittanceLawConfig:
    """Gains and switches of seed 000's law. Validated on construction.

    Attributes:
        external, internal: the two admittances (eq 22, 23).
        adaptive: seed 000's damping adaptation (eq 22-24) for both, or ``None``: constant admittance.
        internal_wrench: (6(N-1),) [N, N m] h_i of eq 20 in OBJECT axes, about the CoM (for N = 2:
            robot 0's internal wrench; robot 1 exerts its opposite); N is checked by the law.
        clik: CLIK gains; warmup_s: [s] the filters pass the desired motion through this long.
    """

    external: FilterGains = field(default_factory=FilterGains)
    internal: FilterGains = field(default_factory=FilterGains)
    adaptive: AdaptiveDampingConfig | None = field(default_factory=AdaptiveDampingConfig)
    internal_wrench: np.ndarray = field(default_factory=lambda: frozen(np.zeros(6)))
    clik: ClikConfig = field(default_factory=ClikConfig)
    warmup_s: float = 0.25

    def __post_init__(self) -> None:
        for name, kind in (("external", FilterGains), ("internal", FilterGains), ("clik", ClikConfig)):
            if not isinstance(getattr(self, name), kind):
                raise ConfigurationError(name, getattr(self, name), f"a {kind.__name__}")
        if self.adaptive is not None and not isinstance(self.adaptive, AdaptiveDampingConfig):
            raise ConfigurationError("adaptive", self.adaptive, "an AdaptiveDampingConfig or None")
        w = as_vector("internal_wrench", self.internal_wrench, freeze=True)
        if w.shape[0] < 6 or w.shape[0] % 6:
            raise ConfigurationError("internal_wrench", w.tolist(), "6 (N - 1) numbers (N robots)")
        object.__setattr__(self, "internal_wrench", w)
        object.__setattr__(self, "warmup_s", as_positive("warmup_s", self.warmup_s, allow_zero=True))


class VariableAdmittanceLaw:
    """Seed 000's law (module docstring). Not thread-safe: one tick at a time."""

    NAME = "variable_admittance"
    STAGES = ("trajectory", "load_distribution", "external", "closed_chain", "internal", "clik")
    STATE_NAMES: tuple[str, ...] = tuple(f"{f}.damping.{a}" for f in ("external", "internal") for a in AXES)
    command_kind = CommandKind.VELOCITY

    def __init__(self, config: VariableAdmittanceLawConfig, context: LawContext) -> None:
        n = context.team_size
        if config.internal_wrench.shape[0] != 6 * (n - 1):
            raise ConfigurationError("internal_wrench", config.internal_wrench.tolist(),
                                     f"6 (N - 1) = {6 * (n - 1)} numbers for a team of N = {n}")
        self.config = config
        self.context = context
        task = context.task
        adaptive = config.adaptive is not None
        self.external = config.external.filter(config.adaptive, adaptive)
        self.internal = config.internal.filter(config.adaptive, adaptive)
        self.chain = ClosedChain(task.T_obj_ee[context.robot_id])
        self.load = LoadDistribution(np.array([Tk[:3, 3] for Tk in task.T_obj_ee]))
        self.clik = Clik.from_model(context.model, config.clik)
        self.base = BaseFrame(context.T_world_base)
        self._i = context.robot_id
        self._gravity = np.array([0.0, 0.0, -task.obj.gravity])
        w = config.internal_wrench.reshape(n - 1, 6)
        self._h_i = w  # object axes, turned with the object each tick
        self._velocity_arm = context.hardware_kind is CommandKind.VELOCITY
        self._counters = context.counters
        self._counters.update(gaps=0, lost_commands=0)
        self._first_running: float | None = None
        self._live = False
        self._phi_ee: tuple[float, float, float] | None = None
        self._applied = np.zeros(context.model.n)
        self._x_or: np.ndarray | None = None  # the object reference of the last tick
        self._x_ri: np.ndarray | None = None
        self._env = np.zeros(6)  # the external filter's input, low-passed (FilterGains.lowpass_hz)
        self._state = frozen(np.concatenate([self.external.damping, self.internal.damping]))

    # ----------------------------------------------------------------------------- ticks
    def run(self, inp: LawInput, st: list[float], at: int) -> LawOutput:
        """A RUNNING tick (module docstring, steps 1-5)."""
        pc = time.perf_counter
        t0 = pc()
        cfg, task = self.config, self.context.task
        t, dt = inp.t, inp.dt
        x_od, xd_od, xdd_od = (np.asarray(v, dtype=float) for v in task.trajectory(t - task.t_start))
        t1 = pc()
        st[at] = t1 - t0
        if self._first_running is None:
            self._first_running = t
        warm = t - self._first_running < cfg.warmup_s
        if warm or not self._live:
            self._start_filters(x_od, xd_od, xdd_od, resume=not warm and self._x_or is not None)
        # 1. load distribution on the sticks of the last object reference (eq 10-21)
        R_o = rotation((self._x_or if self._x_or is not None else x_od)[3:])
        r = self.load.sticks(R_o)
        h_m, _, h_I = self.load.split(r, inp.h_e)                                     # eq 21
        h_Id = self.load.internal(r, (self._h_i.reshape(-1, 2, 3) @ R_o.T).reshape(-1))    # eq 18, 20
        h_md = self._desired_object_wrench(x_od, xd_od, xdd_od)                       # eq 10
        t2 = pc()
        st[at + 1] = t2 - t1
        env = self._lowpass(h_md - h_m, dt, cfg.external.lowpass_hz, warm)  # the environment's wrench on the object
        if warm or not cfg.external.enabled:
            x_or, xd_or, xdd_or = x_od, xd_od, xdd_od
        else:
            x_or, xd_or, xdd_or = self.external.step(x_od, xd_od, xdd_od, _generalized(x_od, env), ZEROS6, dt)  # eq 22, 24
        t3 = pc()
        st[at + 2] = t3 - t2
        x_di, xd_di, xdd_di = (np.array(v) for v in self.chain.ee_motion_floats(
            x_or.tolist(), xd_or.tolist(), xdd_or.tolist(), self._phi_ee))            # eq 3 (seed 001 eq 10)
        self._phi_ee = tuple(x_di[3:].tolist())
        t4 = pc()
        st[at + 3] = t4 - t3
        u_int = h_Id[self._i] - h_I[self._i]  # on the end effector: back off when pushing too hard
        if warm or not cfg.internal.enabled:
            x_ri, xd_ri = x_di, xd_di
        else:
            x_ri, xd_ri, _ = self.internal.step(x_di, xd_di, xdd_di, _generalized(x_di, u_int), ZEROS6, dt)  # eq 23, 24
        t5 = pc()
        st[at + 4] = t5 - t4
        R_base_ref, p_base_ref, twist_base = self.base.twist_motion_floats(x_ri.tolist(), xd_ri.tolist())
        self._sync_clik(dt, inp.sample)
        q_dot = self.clik.step_floats(inp.terms, p_base_ref, np.array(R_base_ref).reshape(3, 3), twist_base,
                                      self.context.dt).q_dot
        st[at + 5] = pc() - t5
        self._x_or, self._x_ri = x_or, x_ri
        self._state = frozen(np.concatenate([self.external.damping, self.internal.damping]))
        refs = np.array([x_or, xd_or, x_di, x_ri])
        refs.setflags(write=False)
        h_o, h_int, gamma = (frozen(v) for v in (h_m, h_I[self._i], env))
        return LawOutput(q_dot, h_o, gamma, h_int, frozen(x_od), refs[0], refs[1], refs[2], refs[3], self._state)

    def brake(self, inp: LawInput, reason: str, st: list[float], at: int) -> LawOutput:
        """A tick outside RUNNING with a valid sample: CLIK's limited braking toward rest."""
        pc = time.perf_counter
        t0 = pc()
        task = self.context.task
        x_od = np.asarray(task.trajectory(inp.t - task.t_start).x, dtype=float)
        st[at] = pc() - t0
        self._live = False
        self._sync_clik(inp.dt, inp.sample)
        t1 = pc()
        cmd = self.clik.brake(self.context.dt, reason=reason).q_dot
        st[at + 5] = pc() - t1
        x_ee = pose_vector(inp.T_world_ee)
        x_or = frozen(self._x_or if self._x_or is not None else x_od)
        return LawOutput(cmd, ZEROS6, ZEROS6, ZEROS6, frozen(x_od), x_or, ZEROS6, x_ee, x_ee, self._state)

    def hold(self, reason: str) -> np.ndarray:
        """A tick on an invalid own sample: CLIK's braking from the last command."""
        self._live = False
        return self.clik.brake(self.context.dt, reason=reason).q_dot

    # ----------------------------------------------------------------------------- parts
    def _desired_object_wrench(self, x: np.ndarray, xd: np.ndarray, xdd: np.ndarray) -> np.ndarray:
        """h_md (6,) of the desired object motion (eq 10), world, about the CoM."""
        obj = self.context.task.obj
        phi = x[3:]
        twist = generalized_to_twist(phi, xd)
        acc = generalized_to_twist_acc(phi, xd, xdd)
        return desired_object_wrench(obj.mass, obj.inertia_body, rotation(phi), acc[:3], twist[3:], acc[3:],
                                     self._gravity)

    def _lowpass(self, env: np.ndarray, dt: float, f_c: float, reset: bool) -> np.ndarray:
        """First-order low-pass of the external input: y += (1 - exp(-2 pi f_c dt)) (u - y); f_c = 0: none."""
        if f_c <= 0.0 or reset or not self._live:
            self._env = np.array(env, dtype=float)
            return self._env
        self._env += (1.0 - np.exp(-2.0 * np.pi * f_c * dt)) * (env - self._env)
        return self._env.copy()

    def _start_filters(self, x_od: np.ndarray, xd_od: np.ndarray, xdd_od: np.ndarray, resume: bool) -> None:
        """Warm-up: both filters on the desired motion. Resume after a brake: each from its last
        reference, at rest (the arm braked there)."""
        if resume and self._x_ri is not None:
            self.external.reset(self._x_or)
            self.internal.reset(self._x_ri)
        else:
            self.external.reset(x_od, xd_od)
            x_di, xd_di, _ = self.chain.ee_motion(x_od, xd_od, xdd_od, self._phi_ee)
            self.internal.reset(x_di, xd_di)
        self._live = True

    def _sync_clik(self, dt: float, sample: ArmSample) -> None:
        """Make CLIK's previous command the one the arm applied (seed 001's law explains the cases;
        on a set-point arm the previous velocity is unknown, so only gaps and lost commands count)."""
        applied = sample.applied
        if applied is not None and len(applied) == self.context.model.n and self._velocity_arm:
            v = as_floats(applied)
            if v != self.clik.last_command_floats:
                self._counters["lost_commands"] += 1
            self.clik.restart(v)
            self._applied = v
            return
        if sample.previous_command_lost:
            self._counters["lost_commands"] += 1
            self.clik.reset(self._applied)
        elif dt > 1.5 * self.context.dt:
            self._counters["gaps"] += 1
            self.clik.reset(self.clik.last_command)
        self._applied = self.clik.last_command


def _generalized(x: np.ndarray, h: np.ndarray) -> np.ndarray:
    """T_A(phi)^T h (6,): a wrench [f; mu] (world) as the generalized force dual to [p'; phi']."""
    out = np.array(h, dtype=float)
    out[3:] = T(x[3:]).T @ out[3:]
    return out
