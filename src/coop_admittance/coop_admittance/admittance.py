"""External (object) and internal (end-effector) admittance filters (seed 001 section V, eq 18-20).

Both filters are written in the *error* ``e = x_d - x_r`` (6,) [m, rad] (world, Euler
coordinates) and integrate one linear second-order system per step,

    Minert e'' + D e' + K e = u + f_law,        x_r = x_d - e, x_r' = x_d' - e', x_r'' = x_d'' - e'',

where ``u`` is the dead-zoned wrench error and ``f_law`` the extra force of the damping law
(zero for :class:`~coop_admittance.adaptive_damping.ConstantDamping`, ``B Phi`` for seed 000's
:class:`~coop_admittance.adaptive_damping.AdaptiveDamping`).

External filter (outer loop). Eq 18 reads ``(A - I) M_o x_r'' + D_o x_r' + K_o x_r + gamma_o =
C_o x_o' + g_o + A M_o x_d'' + D_o x_d' + K_o x_d``. With the object dynamics eq 3 under the
paper's perfect-tracking assumption ``x_o = x_r`` it is the closed loop eq 19,
``A M_o e'' + D_o e' + K_o e = gamma_env``. The filter integrates eq 19 with the *estimated*
environment wrench

    gamma_env_hat = gamma_o - (M_o x_r''(k-1) + C_o x_r'(k-1) + g_o),   gamma_o = T_A^T h_o,

(eq 3 evaluated on the previous reference, which is what the robots were tracking when the
wrench was measured), and the dead-zone acts on that estimate:
``u = dz(gamma_env_hat - gamma_env_d)`` (``gamma_env_d = 0`` in seed 001). With the dead-zone at
zero this is eq 18 exactly up to a one-step lag of ``x_r''``; when the measured wrench is the
response of the object to the previous reference (a one-sample measurement delay), the lag
cancels and the loop is eq 19 exactly; with no contact the reference equals the desired
trajectory. ``Minert = A M_o(x_r(k-1))`` is positive definite for every ``A >= 1``, including
``A = I``: the first-order degeneracy of eq 18's ``(A - I) M_o`` at ``A = I`` is never inverted,
so no special case is needed. (At ``A = I`` the filter cancels the object's inertia exactly and
relies on the measured wrench containing the object's inertial reaction. Fed a prescribed wrench
that does not, the lagged term acts like a parasitic third-order term ``M_o dt d3x_r/dt3`` and,
per axis, the discrete filter is stable at ``A = 1`` only if roughly ``D^2 > M_o K``: the paper's
gains satisfy it by far (spectral radius 0.9998 at 1 kHz), a light damping such as D = 2,
K = 15, m = 0.8 does not (1.0024), and A = 1.05 already restores it (0.991). The paper's
A = 10-15 is far from that edge.)

Internal filter (inner loop). Eq 20, ``x_r'' = x_d'' + M_i^-1 [D_i e' + K_i e + w]``, must be
driven by the wrench acting ON the end effector, ``w = T_A^T dz(-h_I)``, where ``h_I`` is robot
i's internal contribution as exerted on the object (eq 17, conventions.md): with the paper's
literal ``+h_I`` a squeeze would push the end effector further into the object. In error form
``M_i e'' + D_i e' + K_i e = T_A^T dz(h_I - h_I_d)`` (the dead-zone is odd; ``h_I_d`` is an
optional desired internal wrench, seed 000, zero in seed 001).

Integration. Backward (implicit) Euler on the linear terms: with
``e'_k = e'_{k-1} + dt e''_k`` and ``e_k = e_{k-1} + dt e'_k``,

    (Minert + dt D + dt^2 K) e''_k = u + f_law - D e'_{k-1} - K (e_{k-1} + dt e'_{k-1}),

one 6x6 solve per step (external; diagonal for the internal filter). First order in dt,
L-stable: unconditionally stable for SPD ``Minert`` and ``D, K >= 0``, at 1 kHz, at 5 ms and
under jitter (dt may change every step). The nonlinear terms ``M_o``, ``C_o``, ``T_A`` are
evaluated at the previous reference (explicit). Angle errors are wrapped at (re)initialisation.

Rigid axes. An axis with zero damping and stiffness (and, internal filter, zero inertia) has no
admittance: ``x_r = x_d`` there and its wrench is ignored (seed 000's ``M = diag(1,1,1,0,0,0)``,
``B = diag(60,60,60,0,0,0)``). Switched off (``enabled = False``), a filter passes the desired
motion through unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from coop_admittance.adaptive_damping import ConstantDamping, DampingLaw
from coop_admittance.euler import Motion, pose_difference
from coop_admittance.object_model import ObjectModel
from coop_estimator.deadzone import dead_zone
from coop_estimator.errors import ConfigurationError
from coop_estimator.validation import as_diagonal_gain, as_vector

#: Seed 001 section VI gains.
SEED001_A = (10.0, 10.0, 15.0, 10.0, 10.0, 10.0)
SEED001_K_O = (15.0, 15.0, 25.0, 7.5, 7.5, 7.5)
SEED001_D_O = (75.0, 75.0, 75.0, 50.0, 50.0, 50.0)
SEED001_M_I = (15.0, 15.0, 15.0, 5.0, 5.0, 5.0)
SEED001_K_I = (45.0, 45.0, 50.0, 15.0, 15.0, 15.0)
SEED001_D_I = (80.0, 80.0, 80.0, 25.0, 25.0, 25.0)


def _zeros6() -> np.ndarray:
    return np.zeros(6)


def _gain(name: str, value: object, minimum: float = 0.0) -> np.ndarray:
    """A read-only (6,) diagonal with every entry >= minimum (a diagonal matrix is accepted)."""
    return as_diagonal_gain(name, value, 6, minimum=minimum, strict=False)


def _check_enabled(value: object) -> None:
    if not isinstance(value, bool):
        raise ConfigurationError("enabled", value, "a bool")


def _frozen(mask: np.ndarray) -> np.ndarray:
    mask.setflags(write=False)
    return mask


@dataclass(frozen=True)
class ExternalAdmittanceConfig:
    """Gains and options of the external filter (seed 001 eq 18-19); diagonals as (6,) vectors.

    Attributes:
        A: [-] inertia scaling, every entry >= 1 (eq 18 is stable for eig(A) >= 1).
        D: [N s/m, N m s/rad] damping D_o >= 0; > 0 unless the axis is rigid.
        K: [N/m, N m/rad] stiffness K_o >= 0 (K = 0: no spring to the desired pose, seed 000).
        deadzone: [N, N m] half-widths >= 0 of the dead-zone on gamma_env_hat (generalized).
        enabled: False passes the desired object motion through.
        rigid: derived (6,) bool, axes with D = K = 0 (reference = desired there).
    """

    A: np.ndarray
    D: np.ndarray
    K: np.ndarray
    deadzone: np.ndarray = field(default_factory=_zeros6)
    enabled: bool = True
    rigid: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        A = _gain("A", self.A, 1.0)
        D = _gain("D", self.D)
        K = _gain("K", self.K)
        for i in range(6):
            if D[i] == 0.0 and K[i] > 0.0:
                raise ConfigurationError(f"D[{i}]", 0.0, f"> 0 since K[{i}] = {K[i]:g} > 0 "
                                         f"(D[{i}] = K[{i}] = 0 makes axis {i} rigid)")
        _check_enabled(self.enabled)
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "D", D)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "deadzone", _gain("deadzone", self.deadzone))
        object.__setattr__(self, "rigid", _frozen((D == 0.0) & (K == 0.0)))

    @classmethod
    def seed001(cls, deadzone: object = (0.0,) * 6, enabled: bool = True) -> "ExternalAdmittanceConfig":
        """The paper's gains A = diag(10,10,15,10,10,10), K_o = diag(15,15,25,7.5,7.5,7.5), D_o = diag(75,...,50)."""
        return cls(A=SEED001_A, D=SEED001_D_O, K=SEED001_K_O, deadzone=deadzone, enabled=enabled)


@dataclass(frozen=True)
class InternalAdmittanceConfig:
    """Gains and options of the internal filter (seed 001 eq 20); diagonals as (6,) vectors.

    Per axis either ``M > 0, D > 0, K >= 0`` (an admittance) or ``M = D = K = 0`` (rigid axis).

    Attributes:
        M: [kg, kg m^2] virtual inertia M_i.
        D: [N s/m, N m s/rad] damping D_i.
        K: [N/m, N m/rad] stiffness K_i (0 allowed: force tracking against an unknown environment).
        deadzone: [N, N m] half-widths >= 0 of the dead-zone on the internal wrench (Cartesian).
        enabled: False passes the desired end-effector motion through.
        rigid: derived (6,) bool.
    """

    M: np.ndarray
    D: np.ndarray
    K: np.ndarray
    deadzone: np.ndarray = field(default_factory=_zeros6)
    enabled: bool = True
    rigid: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        M = _gain("M", self.M)
        D = _gain("D", self.D)
        K = _gain("K", self.K)
        rigid = (M == 0.0) & (D == 0.0) & (K == 0.0)
        for i in np.flatnonzero(~rigid):
            for name, arr in (("M", M), ("D", D)):
                if arr[i] == 0.0:
                    raise ConfigurationError(f"{name}[{i}]", 0.0, f"> 0 on an admittance axis "
                                             f"(or M[{i}] = D[{i}] = K[{i}] = 0 for a rigid axis)")
        _check_enabled(self.enabled)
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "D", D)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "deadzone", _gain("deadzone", self.deadzone))
        object.__setattr__(self, "rigid", _frozen(rigid))

    @classmethod
    def seed001(cls, deadzone: object = (0.0,) * 6, enabled: bool = True) -> "InternalAdmittanceConfig":
        """The paper's gains M_i = diag(15,15,15,5,5,5), K_i = diag(45,45,50,15,15,15), D_i = diag(80,...,25)."""
        return cls(M=SEED001_M_I, D=SEED001_D_I, K=SEED001_K_I, deadzone=deadzone, enabled=enabled)


@dataclass(frozen=True)
class FilterState:
    """Snapshot of a filter (copies).

    Attributes:
        x, x_dot, x_ddot: (6,) reference output of the last step (or the reset values), world Euler.
        e, e_dot: (6,) error x_d - x_r and its rate after the last step.
        initialized: False between a reset and the first step.
    """

    x: np.ndarray
    x_dot: np.ndarray
    x_ddot: np.ndarray
    e: np.ndarray
    e_dot: np.ndarray
    initialized: bool


def _vec6(name: str, value: object) -> np.ndarray:
    """A (6,) float array; the fast path (a float64 ndarray) checks the shape only.

    Finiteness is checked once per step on the filter's outputs (NaN and inf propagate to them),
    see :meth:`_AdmittanceFilter._commit`; the slow path validates everything.
    """
    if type(value) is np.ndarray and value.shape == (6,) and value.dtype == np.float64:
        return value
    return as_vector(name, value, 6)


def _dt(dt: object) -> float:
    try:
        out = float(dt)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise ConfigurationError("dt", dt, "a finite number > 0 [s]") from exc
    if not (out > 0.0 and math.isfinite(out)):
        raise ConfigurationError("dt", dt, "a finite number > 0 [s]")
    return out


def _raise_first_non_finite(named: dict[str, np.ndarray | None]) -> None:
    for name, value in named.items():
        if value is not None and not np.isfinite(value).all():
            raise ConfigurationError(name, value, "finite entries (no NaN or inf)")
    raise ConfigurationError("filter state", "non-finite result", "finite inputs and state")


class _AdmittanceFilter:
    """Shared state, reset, pass-through and the backward-Euler step."""

    def __init__(self, D: np.ndarray, K: np.ndarray, rigid: np.ndarray, deadzone: np.ndarray,
                 enabled: bool, damping: DampingLaw | None) -> None:
        self._D, self._K, self._delta = D, K, deadzone
        self._use_dz = bool(np.any(deadzone > 0.0))
        self._rigid_idx = np.flatnonzero(rigid)
        self._law: DampingLaw = damping if damping is not None else ConstantDamping()
        self._constant_law = type(self._law) is ConstantDamping
        self._enabled = enabled
        self._last_u = np.zeros(6)
        self._dt_cached = -1.0
        self._dt_diag = self._d_dtk = np.zeros(6)
        self.reset()

    # --------------------------------------------------------------------------- state
    def reset(self, x0: object | None = None, x0_dot: object | None = None,
              x0_ddot: object | None = None) -> None:
        """Restart the filter.

        Args:
            x0: (6,) [m, rad] the reference of the "previous step", world: what the robots track
                when the first wrench arrives (eq 3 is evaluated on it at the first step) and what
                the first desired sample is compared with: the initial error is
                ``pose_difference(x_d, x0)`` (wrapped angles). ``None`` starts from the first
                desired sample itself (zero error).
            x0_dot, x0_ddot: (6,) its velocity / acceleration (default zero).
        """
        self._x = None if x0 is None else as_vector("x0", x0, 6)
        self._xd = np.zeros(6) if x0_dot is None else as_vector("x0_dot", x0_dot, 6)
        self._xdd = np.zeros(6) if x0_ddot is None else as_vector("x0_ddot", x0_ddot, 6)
        self._e = np.zeros(6)
        self._ed = np.zeros(6)
        self._first = True
        self._law.reset()

    @property
    def state(self) -> FilterState:
        """A copy of the filter state (x is NaN before the first step if reset without x0)."""
        x = np.full(6, np.nan) if self._x is None else self._x.copy()
        return FilterState(x, self._xd.copy(), self._xdd.copy(), self._e.copy(), self._ed.copy(),
                           initialized=not self._first)

    @property
    def enabled(self) -> bool:
        """Whether the filter acts (False: pass-through)."""
        return self._enabled

    def set_enabled(self, enabled: bool) -> None:
        """Switch the filter on/off. Off -> on is bumpless (starts at zero error); on -> off
        makes the reference jump by the current error onto the desired motion."""
        _check_enabled(enabled)
        if enabled != self._enabled:
            self._enabled = enabled
            self._e = np.zeros(6)
            self._ed = np.zeros(6)
            self._law.reset()

    @property
    def last_wrench_error(self) -> np.ndarray:
        """u (6,) [N, N m] of the last step: dead-zoned generalized wrench error driving the filter."""
        return self._last_u.copy()

    @property
    def damping_law(self) -> DampingLaw:
        """The damping law the filter calls each step."""
        return self._law

    # --------------------------------------------------------------------------- shared step
    def _begin(self, x_d: np.ndarray, xd_d: np.ndarray, xdd_d: np.ndarray) -> None:
        """On the first step after a reset: initialise the error (wrapped angles, rigid axes 0)."""
        if self._x is None:
            self._x, self._xd, self._xdd = x_d.copy(), xd_d.copy(), xdd_d.copy()
            self._e, self._ed = np.zeros(6), np.zeros(6)
        else:
            self._e = pose_difference(x_d, self._x)
            self._ed = xd_d - self._xd
            self._e[self._rigid_idx] = 0.0
            self._ed[self._rigid_idx] = 0.0
        self._first = False

    def _pass_through(self, x_d: np.ndarray, xd_d: np.ndarray, xdd_d: np.ndarray) -> Motion:
        out = np.array([x_d, xd_d, xdd_d])
        if not np.isfinite(out).all():
            _raise_first_non_finite({"x_d": x_d, "x_d_dot": xd_d, "x_d_ddot": xdd_d})
        out.setflags(write=False)
        self._x, self._xd, self._xdd = out[0], out[1], out[2]
        self._e, self._ed = np.zeros(6), np.zeros(6)
        self._last_u = np.zeros(6)
        self._first = False  # the reference is defined (= desired): enabling later is bumpless
        return Motion(out[0], out[1], out[2])

    def _integrate(self, x_d: np.ndarray, xd_d: np.ndarray, xdd_d: np.ndarray, u: np.ndarray,
                   S: np.ndarray, dt: float, named: dict[str, np.ndarray | None]) -> Motion:
        """Backward-Euler step of ``S e'' + D e' + K e = u + f_law``; S (6, 6) (overwritten) or (6,).

        ``named`` maps argument names to inputs, used only to name a non-finite input.
        """
        D, K, e, ed = self._D, self._K, self._e, self._ed
        if dt != self._dt_cached:
            self._dt_cached, self._dt_diag, self._d_dtk = dt, dt * D + (dt * dt) * K, D + dt * K
        rhs = u - self._d_dtk * ed - K * e          # u - D e'_{k-1} - K (e_{k-1} + dt e'_{k-1})
        if not self._constant_law:
            if not np.isfinite(u).all():  # keep the law's memory clean
                _raise_first_non_finite(named)
            rhs += self._law.extra_force(u, D, dt)
        r = self._rigid_idx
        if S.ndim == 2:
            S.ravel()[::7] += self._dt_diag        # S is a fresh C-contiguous 6x6: its diagonal
            if r.size:
                S[r, :] = 0.0
                S[:, r] = 0.0
                S[r, r] = 1.0
                rhs[r] = 0.0
            edd = np.linalg.solve(S, rhs)
        else:
            denom = S + self._dt_diag
            if r.size:
                denom[r] = 1.0
                rhs[r] = 0.0
            edd = rhs / denom
        ed = ed + dt * edd
        e = e + dt * ed
        out = np.empty((3, 6))
        np.subtract(x_d, e, out=out[0])
        np.subtract(xd_d, ed, out=out[1])
        np.subtract(xdd_d, edd, out=out[2])
        if not np.isfinite(out).all():  # NaN/inf inputs propagate here; the state is untouched
            _raise_first_non_finite(named)
        out.setflags(write=False)  # the rows are returned and kept as state: never written again
        self._e, self._ed, self._last_u = e, ed, u
        self._x, self._xd, self._xdd = out[0], out[1], out[2]
        return Motion(out[0], out[1], out[2])


class ExternalAdmittance(_AdmittanceFilter):
    """Object reference trajectory from the desired one and the estimated external wrench (eq 18-19).

    Args:
        config: gains, dead-zone, enabled flag.
        obj: the object model (M_o, C_o, g_o of eq 3).
        damping: damping law (default constant D_o; seed 000 adaptive optional).
    """

    def __init__(self, config: ExternalAdmittanceConfig, obj: ObjectModel,
                 damping: DampingLaw | None = None) -> None:
        self.config = config
        self.object = obj
        self._A_col = config.A[:, None].copy()
        self._last_gamma = np.zeros(6)
        super().__init__(config.D, config.K, config.rigid, config.deadzone, config.enabled, damping)

    @property
    def last_gamma_env_hat(self) -> np.ndarray:
        """gamma_env_hat (6,) [N, N m] of the last step, before the dead-zone (generalized)."""
        return self._last_gamma.copy()

    def step(self, x_d: object, x_d_dot: object, x_d_ddot: object, h_o: object, dt: float,
             h_env_d: object | None = None) -> Motion:
        """One filter step.

        Args:
            x_d, x_d_dot, x_d_ddot: (6,) desired object pose [m, rad], generalized velocity and
                acceleration, world, Euler.
            h_o: (6,) [N, N m] estimated wrench of the robots on the object ^i h_o (eq 16),
                world, moment about the CoM.
            dt: [s] time since the previous step (> 0; may vary).
            h_env_d: optional (6,) desired wrench of the object on the environment (world, about
                the CoM); default zero (seed 001).

        Returns:
            The object reference :class:`Motion` (x_or, x_or', x_or''), world, read-only arrays.

        Raises:
            ShapeError / ConfigurationError: wrong shape, non-finite entry (the state is unchanged).
        """
        x_d, xd_d, xdd_d = _vec6("x_d", x_d), _vec6("x_d_dot", x_d_dot), _vec6("x_d_ddot", x_d_ddot)
        h_o = _vec6("h_o", h_o)
        dt = _dt(dt)
        h_d = None if h_env_d is None else _vec6("h_env_d", h_env_d)
        if not self._enabled:
            return self._pass_through(x_d, xd_d, xdd_d)
        if self._first:
            self._begin(x_d, xd_d, xdd_d)
        M, c, g, Tm = self.object.terms(self._x[3:], self._xd[3:])  # eq 3 at the previous reference
        TT = Tm.T
        gamma = h_o.copy()
        gamma[3:] = TT @ h_o[3:]                                 # gamma_o = T_A^T h_o (eq 3)
        gamma -= M @ self._xdd + c + g                           # gamma_env_hat (eq 3, x_o = x_or)
        self._last_gamma = gamma
        if h_d is not None:
            gamma = gamma.copy()
            gamma[:3] -= h_d[:3]
            gamma[3:] -= TT @ h_d[3:]
        u = dead_zone(gamma, self._delta) if self._use_dz else gamma  # eq 19 right-hand side
        named = {"x_d": x_d, "x_d_dot": xd_d, "x_d_ddot": xdd_d, "h_o": h_o, "h_env_d": h_d}
        return self._integrate(x_d, xd_d, xdd_d, u, self._A_col * M, dt, named)  # A M_o e'' + ... (eq 19)


class InternalAdmittance(_AdmittanceFilter):
    """End-effector reference from its desired motion and the own internal wrench (eq 20, sign-corrected).

    Args:
        config: gains, dead-zone, enabled flag.
        damping: damping law (default constant D_i; seed 000 adaptive optional).
    """

    def __init__(self, config: InternalAdmittanceConfig, damping: DampingLaw | None = None) -> None:
        self.config = config
        self._M = config.M
        super().__init__(config.D, config.K, config.rigid, config.deadzone, config.enabled, damping)

    def step(self, x_d: object, x_d_dot: object, x_d_ddot: object, h_int: object, dt: float,
             h_int_d: object | None = None) -> Motion:
        """One filter step.

        Args:
            x_d, x_d_dot, x_d_ddot: (6,) desired end-effector motion (closed chain, eq 10), world, Euler.
            h_int: (6,) [N, N m] ^i h_Ii, robot i's contribution to the internal wrench as exerted
                ON THE OBJECT (eq 17), world, moment about the end-effector point.
            dt: [s] (> 0; may vary).
            h_int_d: optional (6,) desired internal wrench on the object (seed 000); default zero.

        Returns:
            The end-effector reference :class:`Motion` (x_ri, x_ri', x_ri''), world, read-only.

        Raises:
            ShapeError / ConfigurationError: wrong shape, non-finite entry (the state is unchanged).
        """
        x_d, xd_d, xdd_d = _vec6("x_d", x_d), _vec6("x_d_dot", x_d_dot), _vec6("x_d_ddot", x_d_ddot)
        h = _vec6("h_int", h_int)
        dt = _dt(dt)
        h_des = None if h_int_d is None else _vec6("h_int_d", h_int_d)
        if not self._enabled:
            return self._pass_through(x_d, xd_d, xdd_d)
        if self._first:
            self._begin(x_d, xd_d, xdd_d)
        if h_des is not None:
            h = h - h_des
        w = dead_zone(h, self._delta) if self._use_dz else h.copy()  # dz(h_I - h_I_d) = -dz(-(...))
        r, p, y = self._x[3:].tolist()
        cp, sp, cy, sy = math.cos(p), math.sin(p), math.cos(y), math.sin(y)
        m0, m1, m2 = w[3:].tolist()
        w[3] = cy * cp * m0 + sy * cp * m1 - sp * m2            # u = T_A^T dz(h_I - h_I_d)
        w[4] = -sy * m0 + cy * m1                               #   = -T_A^T dz(-h_I ...): eq 20 with
        w[5] = m2                                               #   the wrench ON the end effector
        named = {"x_d": x_d, "x_d_dot": xd_d, "x_d_ddot": xdd_d, "h_int": h_int, "h_int_d": h_des}
        return self._integrate(x_d, xd_d, xdd_d, w, self._M, dt, named)
