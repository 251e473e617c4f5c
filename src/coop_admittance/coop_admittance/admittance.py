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
trajectory. ``Minert = A M_o(x_r(k-1))`` has positive eigenvalues for every diagonal
``A >= 1``, including ``A = I`` (it is similar to ``A^1/2 M_o A^1/2``; it is symmetric only when A's
rotational entries are equal, as the paper's are): the first-order degeneracy of eq 18's
``(A - I) M_o`` at ``A = I`` is never inverted, so no special case is needed. (At ``A = I`` the filter cancels the object's inertia exactly and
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

one linear solve per step (``M_o`` is block diagonal: three divisions and a 3x3 solve for the
external filter, six divisions for the internal one). First order in dt,
L-stable: unconditionally stable for ``D, K >= 0`` (divided by A the error dynamics read
``M_o e'' + A^-1 D e' + A^-1 K e``, SPD coefficients), at 1 kHz, at 5 ms and under jitter (dt may
change every step). The nonlinear terms ``M_o``, ``C_o``, ``T_A`` are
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
from coop_estimator.deadzone import dead_zone_floats
from coop_estimator.errors import ConfigurationError
from coop_estimator.validation import as_diagonal_gain, as_vector, frozen

#: Seed 001 section VI gains.
SEED001_A = (10.0, 10.0, 15.0, 10.0, 10.0, 10.0)
SEED001_K_O = (15.0, 15.0, 25.0, 7.5, 7.5, 7.5)
SEED001_D_O = (75.0, 75.0, 75.0, 50.0, 50.0, 50.0)
SEED001_M_I = (15.0, 15.0, 15.0, 5.0, 5.0, 5.0)
SEED001_K_I = (45.0, 45.0, 50.0, 15.0, 15.0, 15.0)
SEED001_D_I = (80.0, 80.0, 80.0, 25.0, 25.0, 25.0)

#: The robot node's default D_i (``internal.D``): 3x seed 001's, for grasps stiffer than seed 001's
#: cell. Eq 20 on a grasp of stiffness k_s [N/m] whose wrench reaches the filter through the
#: momentum observer's first-order lag tau_O = 1/K_O [s] closes the loop
#: (M s^2 + D s + K)(1 + tau_O s) + k_s = 0, stable (Routh-Hurwitz) while
#: (M + D tau_O)(D + K tau_O) > M tau_O (K + k_s), i.e. D >~ tau_O k_s: with M = 15, K = 45 and
#: tau_O = 20 ms, D = 80 N s/m holds to k_s ~ 4.4 kN/m and D = 240 to ~16 kN/m. In the simulated
#: cells k_s grows with the carried mass (MuJoCo's weld is a spring of fixed time constant, so its
#: N/m scale with the inertia it holds): with seed 001's D_i the internal filter oscillates at
#: 4-5 Hz on generated cells with objects of 2.6 kg and more, its squeeze growing until an arm
#: stops on REFLEX (docs/generalization.md, "Heavier objects"). The rotational entries keep seed
#: 001's ratio. Seed 001's own experiment (config/experiments/panda3_board.yaml) sets the paper's.
DEFAULT_D_I = tuple(3.0 * d for d in SEED001_D_I)


def _zeros6() -> np.ndarray:
    return np.zeros(6)


def _gain(name: str, value: object, minimum: float = 0.0) -> np.ndarray:
    """A read-only (6,) diagonal with every entry >= minimum (a diagonal matrix is accepted)."""
    return as_diagonal_gain(name, value, 6, minimum=minimum, strict=False)


def _check_enabled(value: object) -> None:
    if not isinstance(value, bool):
        raise ConfigurationError("enabled", value, "a bool")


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
        object.__setattr__(self, "rigid", frozen((D == 0.0) & (K == 0.0), bool, copy=False))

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
        object.__setattr__(self, "rigid", frozen(rigid, bool, copy=False))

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


def _in6(name: str, value: object) -> list[float]:
    """Six Python floats; the fast path (a (6,) float64 ndarray) checks the shape only.

    Finiteness is checked once per step on the filter's outputs, to which NaN and inf propagate
    (see ``_AdmittanceFilter._finish``); the slow path validates everything.
    """
    if type(value) is np.ndarray and value.shape == (6,) and value.dtype == np.float64:
        return value.tolist()
    return as_vector(name, value, 6).tolist()


def _dt(dt: object) -> float:
    try:
        out = float(dt)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise ConfigurationError("dt", dt, "a finite number > 0 [s]") from exc
    if not (out > 0.0 and math.isfinite(out)):
        raise ConfigurationError("dt", dt, "a finite number > 0 [s]")
    return out


def _raise_first_non_finite(names: tuple[str, ...], values: tuple[object, ...]) -> None:
    """Raise naming the first input (``names[k]`` for ``values[k]``) with a NaN or inf entry."""
    for name, value in zip(names, values):
        if value is not None and not np.isfinite(np.asarray(value, dtype=float)).all():
            raise ConfigurationError(name, value, "finite entries (no NaN or inf)")
    raise ConfigurationError("filter state", "non-finite result", "finite inputs and state")


def _read_only_motion(x: list[float], xd: list[float], xdd: list[float]) -> Motion:
    """The public form of a filter's output: three read-only rows of one new (3, 6) array."""
    out = np.array([x, xd, xdd])
    out.setflags(write=False)
    return Motion(out[0], out[1], out[2])


def _solve3(S: list[float], b: list[float]) -> tuple[float, float, float]:
    """x with S x = b for a row-major 3x3 S (Cramer's rule; S is well conditioned here: it is
    A M_rot + dt D + dt^2 K with M_rot positive definite and A, D, K diagonal >= 0, A >= 1)."""
    s0, s1, s2, s3, s4, s5, s6, s7, s8 = S
    c0, c1, c2 = s4 * s8 - s5 * s7, s5 * s6 - s3 * s8, s3 * s7 - s4 * s6   # cofactors, row 0
    inv_det = 1.0 / (s0 * c0 + s1 * c1 + s2 * c2)
    b0, b1, b2 = b
    return ((b0 * c0 + b1 * (s2 * s7 - s1 * s8) + b2 * (s1 * s5 - s2 * s4)) * inv_det,
            (b0 * c1 + b1 * (s0 * s8 - s2 * s6) + b2 * (s2 * s3 - s0 * s5)) * inv_det,
            (b0 * c2 + b1 * (s1 * s6 - s0 * s7) + b2 * (s0 * s4 - s1 * s3)) * inv_det)


class _AdmittanceFilter:
    """Shared state, reset, pass-through and the backward-Euler update (on Python floats)."""

    #: names of ``step``'s six arguments besides dt, for error messages (set by each subclass)
    _INPUTS: tuple[str, ...]

    def __init__(self, D: np.ndarray, K: np.ndarray, rigid: np.ndarray, deadzone: np.ndarray,
                 enabled: bool, damping: DampingLaw | None) -> None:
        self._D, self._K, self._delta = D, K, deadzone
        self._deltal = deadzone.tolist()
        self._Dl, self._Kl = D.tolist(), K.tolist()
        self._use_dz = bool(np.any(deadzone > 0.0))
        self._rigid = rigid.tolist()
        self._any_rigid = any(self._rigid)
        self._law: DampingLaw = damping if damping is not None else ConstantDamping()
        self._constant_law = type(self._law) is ConstantDamping
        self._enabled = enabled
        self._last_u = [0.0] * 6
        self._dt_cached = -1.0
        self._dd = [0.0] * 6   # dt D + dt^2 K
        self._dk = [0.0] * 6   # D + dt K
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
        self._x = None if x0 is None else as_vector("x0", x0, 6).tolist()
        self._xd = [0.0] * 6 if x0_dot is None else as_vector("x0_dot", x0_dot, 6).tolist()
        self._xdd = [0.0] * 6 if x0_ddot is None else as_vector("x0_ddot", x0_ddot, 6).tolist()
        self._e = [0.0] * 6
        self._ed = [0.0] * 6
        self._first = True
        self._law.reset()

    @property
    def state(self) -> FilterState:
        """A copy of the filter state (x is NaN before the first step if reset without x0)."""
        x = [math.nan] * 6 if self._x is None else self._x
        rows = np.array([x, self._xd, self._xdd, self._e, self._ed])  # one copy, five rows
        return FilterState(rows[0], rows[1], rows[2], rows[3], rows[4], initialized=not self._first)

    @property
    def initialized(self) -> bool:
        """False between a reset and the first step (as ``state.initialized``, without the copy)."""
        return not self._first

    @property
    def reference_pose(self) -> np.ndarray:
        """x (6,) [m, rad] of the last step or reset, world (as ``state.x``, a new array)."""
        return np.full(6, np.nan) if self._x is None else np.array(self._x)

    @property
    def reference_floats(self) -> list[float] | None:
        """x of the last step or reset as six floats, world (:attr:`reference_pose` without the
        copy, for the per-cycle path: the filter's own list, not to be modified), ``None`` after a
        reset without x0."""
        return self._x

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
            self._e = [0.0] * 6
            self._ed = [0.0] * 6
            self._law.reset()

    def _set_gains(self, D: np.ndarray, K: np.ndarray, rigid: np.ndarray, deadzone: np.ndarray) -> None:
        """New damping, stiffness and dead-zone from the next step on (a validated configuration's).

        The state (reference, error and its rate) is kept: the new gains act on the current error,
        so the reference moves on smoothly (its acceleration changes, its pose and velocity do
        not). An axis that becomes rigid drops its error (x_r = x_d there from the next step); an
        axis that stops being rigid starts from zero error (bumpless).
        """
        new_rigid = rigid.tolist()
        for i, (was, now) in enumerate(zip(self._rigid, new_rigid)):
            if was != now:
                self._e[i] = self._ed[i] = 0.0
        self._D, self._K, self._delta = D, K, deadzone
        self._deltal = deadzone.tolist()
        self._Dl, self._Kl = D.tolist(), K.tolist()
        self._use_dz = bool(np.any(deadzone > 0.0))
        self._rigid = new_rigid
        self._any_rigid = any(new_rigid)
        self._dt_cached = -1.0  # dt D + dt^2 K are refreshed at the next step

    @property
    def last_wrench_error(self) -> np.ndarray:
        """u (6,) [N, N m] of the last step: dead-zoned generalized wrench error driving the filter."""
        return np.array(self._last_u)

    @property
    def damping_law(self) -> DampingLaw:
        """The damping law the filter calls each step."""
        return self._law

    # --------------------------------------------------------------------------- shared step
    def _begin(self, x_d: list[float], xd_d: list[float], xdd_d: list[float]) -> None:
        """On the first step after a reset: initialise the error (wrapped angles, rigid axes 0)."""
        if self._x is None:
            self._x, self._xd, self._xdd = list(x_d), list(xd_d), list(xdd_d)
            self._e, self._ed = [0.0] * 6, [0.0] * 6
        else:
            self._e = pose_difference(np.array(x_d), np.array(self._x)).tolist()
            self._ed = [a - b for a, b in zip(xd_d, self._xd)]
            for i in range(6):
                if self._rigid[i]:
                    self._e[i] = self._ed[i] = 0.0
        self._first = False

    def _checked_step(self, x_d: object, x_d_dot: object, x_d_ddot: object, h: object, dt: object,
                      h_d: object) -> Motion:
        """The public ``step``: validate the arguments (named by the subclass's ``_INPUTS``), run
        ``step_floats`` and return its result as read-only arrays."""
        names = self._INPUTS
        floats = [_in6(name, value) for name, value in zip(names[:4], (x_d, x_d_dot, x_d_ddot, h))]
        dt_f = _dt(dt)
        hd = None if h_d is None else _in6(names[4], h_d)
        return _read_only_motion(*self.step_floats(*floats, dt_f, hd, (x_d, x_d_dot, x_d_ddot, h, h_d)))

    def _pass_through(self, x_d: list[float], xd_d: list[float],
                      xdd_d: list[float]) -> tuple[list[float], list[float], list[float]]:
        if not math.isfinite(float(np.array([x_d, xd_d, xdd_d]).sum())):
            _raise_first_non_finite(("x_d", "x_d_dot", "x_d_ddot"), (x_d, xd_d, xdd_d))
        self._x, self._xd, self._xdd = list(x_d), list(xd_d), list(xdd_d)
        self._e, self._ed = [0.0] * 6, [0.0] * 6
        self._last_u = [0.0] * 6
        self._first = False  # the reference is defined (= desired): enabling later is bumpless
        return x_d, xd_d, xdd_d

    def _rhs(self, u: list[float], dt: float, names: tuple[str, ...], inputs: tuple[object, ...]) -> list[float]:
        """u + f_law - D e'_{k-1} - K (e_{k-1} + dt e'_{k-1}); refreshes the dt-dependent diagonals."""
        if dt != self._dt_cached:
            self._dt_cached = dt
            self._dd = [dt * d + dt * dt * k for d, k in zip(self._Dl, self._Kl)]
            self._dk = [d + dt * k for d, k in zip(self._Dl, self._Kl)]
        rhs = [ui - dk * ed - k * e for ui, dk, ed, k, e in zip(u, self._dk, self._ed, self._Kl, self._e)]
        if not self._constant_law:
            if not all(math.isfinite(v) for v in u):  # keep the law's memory clean
                _raise_first_non_finite(names, inputs)
            extra = self._law.extra_force(np.array(u), self._D, dt).tolist()
            rhs = [r + f for r, f in zip(rhs, extra)]
        return rhs

    def _finish(self, x_d: list[float], xd_d: list[float], xdd_d: list[float], edd: list[float],
                u: list[float], dt: float, names: tuple[str, ...],
                inputs: tuple[object, ...]) -> tuple[list[float], list[float], list[float]]:
        """e'_k = e'_{k-1} + dt e''_k, e_k = e_{k-1} + dt e'_k (backward Euler); x_r = x_d - e."""
        ed, e, x, xd, xdd = [], [], [], [], []
        for ed_prev, e_prev, edd_j, x_j, xd_j, xdd_j in zip(self._ed, self._e, edd, x_d, xd_d, xdd_d):
            ed_j = ed_prev + dt * edd_j   # one loop: five list comprehensions cost twice as much
            e_j = e_prev + dt * ed_j
            ed.append(ed_j)
            e.append(e_j)
            x.append(x_j - e_j)
            xd.append(xd_j - ed_j)
            xdd.append(xdd_j - edd_j)
        if not math.isfinite(sum(x) + sum(xd) + sum(xdd)):  # NaN/inf inputs end up here; state untouched
            _raise_first_non_finite(names, inputs)
        self._e, self._ed, self._last_u = e, ed, u
        self._x, self._xd, self._xdd = x, xd, xdd
        return x, xd, xdd

    def _dead_zone(self, w: list[float]) -> list[float]:
        return dead_zone_floats(w, self._deltal) if self._use_dz else w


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
        self._Al = config.A.tolist()
        self._m = obj.mass
        self._mg = obj.mass * obj.gravity
        self._last_gamma = [0.0] * 6
        super().__init__(config.D, config.K, config.rigid, config.deadzone, config.enabled, damping)

    def reconfigure(self, config: ExternalAdmittanceConfig) -> None:
        """Run on ``config`` from the next step on: gains and dead-zone as :meth:`_set_gains`
        describes, A at once, ``enabled`` as :meth:`set_enabled` (between two steps only)."""
        if not isinstance(config, ExternalAdmittanceConfig):
            raise ConfigurationError("config", type(config).__name__, "an ExternalAdmittanceConfig")
        self.config = config
        self._Al = config.A.tolist()
        self._set_gains(config.D, config.K, config.rigid, config.deadzone)
        self.set_enabled(config.enabled)

    @property
    def last_gamma_env_hat(self) -> np.ndarray:
        """gamma_env_hat (6,) [N, N m] of the last step, before the dead-zone (generalized)."""
        return np.array(self._last_gamma)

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
        return self._checked_step(x_d, x_d_dot, x_d_ddot, h_o, dt, h_env_d)

    _INPUTS = ("x_d", "x_d_dot", "x_d_ddot", "h_o", "h_env_d")

    def step_floats(self, x_d: list[float], x_d_dot: list[float], x_d_ddot: list[float], h_o: list[float],
                    dt: float, h_env_d: list[float] | None = None,
                    inputs: tuple[object, ...] | None = None) -> tuple[list[float], list[float], list[float]]:
        """:meth:`step` on Python floats: the controller's per-cycle path (the same operations).

        The inputs are already six floats each and ``dt`` a float > 0 (not re-validated: the
        caller converted them, e.g. with ``ndarray.tolist()``); finiteness is checked on the
        outputs as in :meth:`step`. ``inputs``: the caller's original arguments, for the message
        naming a non-finite one (default: the lists themselves).

        Returns:
            (x_or, x_or', x_or'') as lists of six floats, world (not to be modified: the filter
            keeps them as its state).

        Raises:
            ConfigurationError: non-finite entry (the state is unchanged).
        """
        xl, xdl, xddl, h, hd = x_d, x_d_dot, x_d_ddot, h_o, h_env_d
        if inputs is None:
            inputs = (x_d, x_d_dot, x_d_ddot, h_o, h_env_d)
        if not self._enabled:
            return self._pass_through(xl, xdl, xddl)
        if self._first:
            self._begin(xl, xdl, xddl)
        # eq 3 on the previous reference (x_o = x_or): M_o, C_o x_dot, T of phi_or
        M, c, t = self.object.rotational_terms(self._x[3:], self._xd[3:])
        _, _, cp, sp, cy, sy = t
        m, a = self._m, self._xdd
        a3, a4, a5 = a[3], a[4], a[5]
        gamma = [h[0] - m * a[0], h[1] - m * a[1], h[2] - m * a[2] - self._mg,      # gamma_env_hat =
                 cy * cp * h[3] + sy * cp * h[4] - sp * h[5] - (M[0] * a3 + M[1] * a4 + M[2] * a5) - c[0],
                 -sy * h[3] + cy * h[4] - (M[3] * a3 + M[4] * a4 + M[5] * a5) - c[1],  # T_A^T h_o
                 h[5] - (M[6] * a3 + M[7] * a4 + M[8] * a5) - c[2]]                  # - (M a + c + g)
        self._last_gamma = gamma
        if hd is not None:  # minus gamma_env_d = T_A^T h_env_d
            gamma = [gamma[0] - hd[0], gamma[1] - hd[1], gamma[2] - hd[2],
                     gamma[3] - (cy * cp * hd[3] + sy * cp * hd[4] - sp * hd[5]),
                     gamma[4] - (-sy * hd[3] + cy * hd[4]), gamma[5] - hd[5]]
        u = self._dead_zone(gamma)                                                  # eq 19 right-hand side
        rhs = self._rhs(u, dt, self._INPUTS, inputs)
        A, dd, rigid = self._Al, self._dd, self._rigid
        # eq 19 with backward Euler: (A M_o + dt D + dt^2 K) e'' = rhs; M_o = blkdiag(m I3, M_rot)
        edd = [0.0 if rigid[i] else rhs[i] / (A[i] * m + dd[i]) for i in range(3)]
        S = [A[3] * M[0] + dd[3], A[3] * M[1], A[3] * M[2],
             A[4] * M[3], A[4] * M[4] + dd[4], A[4] * M[5],
             A[5] * M[6], A[5] * M[7], A[5] * M[8] + dd[5]]
        b = rhs[3:]
        if self._any_rigid:
            for i in range(3):
                if rigid[3 + i]:  # e''_i = 0: identity row and column
                    for k in range(3):
                        S[3 * i + k] = S[3 * k + i] = 0.0
                    S[4 * i] = 1.0
                    b[i] = 0.0
        edd.extend(_solve3(S, b))
        return self._finish(xl, xdl, xddl, edd, u, dt, self._INPUTS, inputs)


class InternalAdmittance(_AdmittanceFilter):
    """End-effector reference from its desired motion and the own internal wrench (eq 20, sign-corrected).

    Args:
        config: gains, dead-zone, enabled flag.
        damping: damping law (default constant D_i; seed 000 adaptive optional).
    """

    def __init__(self, config: InternalAdmittanceConfig, damping: DampingLaw | None = None) -> None:
        self.config = config
        self._Ml = config.M.tolist()
        super().__init__(config.D, config.K, config.rigid, config.deadzone, config.enabled, damping)

    def reconfigure(self, config: InternalAdmittanceConfig) -> None:
        """Run on ``config`` from the next step on: M at once, gains and dead-zone as
        :meth:`_set_gains` describes, ``enabled`` as :meth:`set_enabled` (between two steps only)."""
        if not isinstance(config, InternalAdmittanceConfig):
            raise ConfigurationError("config", type(config).__name__, "an InternalAdmittanceConfig")
        self.config = config
        self._Ml = config.M.tolist()
        self._set_gains(config.D, config.K, config.rigid, config.deadzone)
        self.set_enabled(config.enabled)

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
        return self._checked_step(x_d, x_d_dot, x_d_ddot, h_int, dt, h_int_d)

    _INPUTS = ("x_d", "x_d_dot", "x_d_ddot", "h_int", "h_int_d")

    def step_floats(self, x_d: list[float], x_d_dot: list[float], x_d_ddot: list[float], h_int: list[float],
                    dt: float, h_int_d: list[float] | None = None,
                    inputs: tuple[object, ...] | None = None) -> tuple[list[float], list[float], list[float]]:
        """:meth:`step` on Python floats: the controller's per-cycle path (the same operations).

        The inputs are already six floats each and ``dt`` a float > 0 (not re-validated);
        finiteness is checked on the outputs as in :meth:`step`. ``inputs``: the caller's original
        arguments, for the message naming a non-finite one (default: the lists themselves).

        Returns:
            (x_ri, x_ri', x_ri'') as lists of six floats, world (not to be modified: the filter
            keeps them as its state).

        Raises:
            ConfigurationError: non-finite entry (the state is unchanged).
        """
        xl, xdl, xddl, h = x_d, x_d_dot, x_d_ddot, h_int
        if inputs is None:
            inputs = (x_d, x_d_dot, x_d_ddot, h_int, h_int_d)
        if h_int_d is not None:
            h = [a - b for a, b in zip(h, h_int_d)]
        if not self._enabled:
            return self._pass_through(xl, xdl, xddl)
        if self._first:
            self._begin(xl, xdl, xddl)
        w = self._dead_zone(h)              # dz(h_I - h_I_d) = -dz(-(h_I - h_I_d)): minus the wrench ON the ee
        _, p, y = self._x[3:]
        cp, sp, cy, sy = math.cos(p), math.sin(p), math.cos(y), math.sin(y)
        u = [w[0], w[1], w[2],              # u = -T_A^T dz(-h_I): eq 20 driven by the wrench on the ee
             cy * cp * w[3] + sy * cp * w[4] - sp * w[5], -sy * w[3] + cy * w[4], w[5]]
        rhs = self._rhs(u, dt, self._INPUTS, inputs)
        M, dd, rigid = self._Ml, self._dd, self._rigid
        edd = [0.0 if rigid[i] else rhs[i] / (M[i] + dd[i]) for i in range(6)]   # (M_i + dt D + dt^2 K) e''
        return self._finish(xl, xdl, xddl, edd, u, dt, self._INPUTS, inputs)
