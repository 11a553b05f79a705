"""The keyframe CPG of the paper (Section IV, eq. 5-8), ERRATA conventions.

One Hopf oscillator per leg, state (x, y) in the plane of the stride. Phase
theta = atan2(y, x) increases with time; swing is theta in [0, pi] (y >= 0),
stance [pi, 2pi]; 0 = liftoff (rear), pi = touchdown (front).

Angular velocity of leg i (eq. 5, signs fixed by ERRATA):

    omega_i = feedforward_i + kuramoto_i,  clipped to [0, omega_max]
    kuramoto_i = +lam * sum_j sin(theta_j - theta_i - dphi_ij)   (swing legs)
    dphi_ij = kappa_j - kappa_i  (kappa: the target keyframe's phases)

and the phase moves at psi (eq. 8): psi = omega in swing, psi = gamma *
omega / (r * max(|sin theta|, sin_clamp)) in stance, so a stance foot moves
on the ground at the constant speed (L/2) * gamma * omega / sqrt(mu).

Integration: for alpha == beta the Hopf system is exactly dr/dt = alpha (mu
- r^2) r, dtheta/dt = psi, so the state is advanced in polar form:
theta += psi * dt (psi held over the step) and r by the *exact* solution of
the amplitude ODE. :func:`hopf_derivative` is the Cartesian reference. The
state is stored in Cartesian (x, y) as in the paper. alpha != beta is
refused (the polar form would no longer be exact).

Feedforward (the project's reading of "forward distance / time left"): with
psi the angular speed is not uniform in stance, so d/P in theta would not
arrive on time. The distance is measured in a *warped phase* W(theta) whose
rate is exactly omega: dW/dtheta = 1 in swing, r * max(|sin theta|, c) /
gamma in stance (closed form, monotone; a full cycle is ~pi + 2 r/gamma,
i.e. ~2pi for gamma = 0.65 ~ 2/pi). omega_ff = (W-distance from theta to
kappa) / P, P = max(time left, dt). Each leg then arrives at its keyframe on
time, and a leg never steps past its target (the step is capped at the
remaining forward distance). The warp uses the leg's current r (on the limit
cycle, sqrt(mu)), so that it matches psi exactly.

Held legs (same phase in the previous and the target keyframe, e.g. raised
legs at pi/2) neither receive nor exert Kuramoto coupling.

Between keyframes the CPG does *not* follow ``Gait.phases_at`` (linear in
theta): the warp and the Kuramoto term bend the path (up to ~0.3 rad for
the tripod with lam = 0, ~0.8 rad for the wave with lam = 2); the
keyframes themselves are hit on time. Measure coupling at keyframe instants.

Scheduling: the gait clock picks the target (:func:`target_of`); a
transition targets ``dest.phases_at(tau*)`` with time left = duration -
elapsed, then the destination's clock continues from tau* * period.

Speed: :meth:`Cpg.propose` runs :func:`_advance_fast`, the same maths in
plain floats (N ~ 6 is too small for numpy to pay off);
:meth:`Cpg._propose_reference` composes the public vectorised functions and
the tests check that both agree to 1e-12. The pure functions live in
:mod:`gaitstudio.cpg_maths` and are re-exported here.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from gaitstudio.cpg_maths import (
    _R_MIN,
    TWO_PI,
    amplitude_step,
    closest_point,
    feedforward_term,
    forward_distance,
    hopf_derivative,
    kuramoto_term,
    phases_at_many,
    psi,
    target_in_times,
    target_of,
    warped_cycle,
    warped_distance,
    warped_from_forward_distance,
    warped_phase,
    wrap_phase,
    wrap_to_pi,
)
from gaitstudio.errors import ControllerError
from gaitstudio.gait import BoolArray, FloatArray, Gait

START_PHASE = 1.5 * math.pi
"""[rad] phase of every oscillator at the start of a run (mid-stance)."""
CLOSEST_POINT = "closest-point"
_HELD_TOL = 1e-9
"""[rad] previous and target phase closer than this: the leg is held."""
_SETTLE_RATE = 0.5
"""[rad/s] least speed at which a held leg (e.g. a raised one) that is just
past its target (within ``overshoot_tol``) moves back onto it; walking legs
never move backward."""


@dataclass(frozen=True)
class CpgParams:
    """CPG parameters (project defaults; the paper gives only gamma).

    Attributes:
        lam: Kuramoto gain lambda [rad/s] (Table II sweeps 0-25; 2 default).
        alpha: Hopf amplitude gain [1/s]; 10 brings r from 0.2 or 2 to
            within 1% of sqrt(mu) in ~0.3 s.
        beta: must equal alpha (polar integration is exact only then).
        mu: squared amplitude of the limit cycle (1: unit circle).
        gamma: eq. (8) normalisation (0.65 ~ 2/pi keeps the stance duration
            ~pi/omega).
        omega_max: bound of omega [rad/s], 4 pi: 1.6 x the fastest nominal
            library speed (the wave gait swings pi in 0.4 s = 2.5 pi rad/s),
            so a late leg can still catch up. Measured: after 0.001 s
            transitions between all 20 ordered library pairs (4 trigger
            phases each) the CPG is coupled within 0.76 destination cycles
            (3 pi: 1.26 cycles). A gait faster than omega_max cannot be
            tracked: raise it for such gaits.
        sin_clamp: lower bound c of |sin theta| in psi. 0.2 bounds psi to
            gamma/(r c) = 3.25 omega, and in the ~0.2 rad clamp zones at
            touchdown and liftoff the foot speed falls linearly to zero
            (a soft touchdown) instead of an infinite angular speed.
        feedforward: use the feedforward term; off, every walking leg gets
            the nominal 2 pi / period plus Kuramoto feedback (the paper's
            "feedback only" comparison).
        constant_ground_speed: use psi of eq. (8); off, psi = omega and the
            warp is the identity.
        overshoot_tol: a target at most this far *behind* theta [rad]
            counts as reached (forward distance 0): the leg waits instead of
            looping 2 pi.
    """

    lam: float = 2.0
    alpha: float = 10.0
    beta: float = 10.0
    mu: float = 1.0
    gamma: float = 0.65
    omega_max: float = 4.0 * math.pi
    sin_clamp: float = 0.2
    feedforward: bool = True
    constant_ground_speed: bool = True
    overshoot_tol: float = 0.05

    def __post_init__(self) -> None:
        checks = {
            "lam": self.lam >= 0.0,
            "alpha": self.alpha > 0.0,
            "beta": self.beta > 0.0,
            "mu": self.mu > 0.0,
            "gamma": self.gamma > 0.0,
            "omega_max": self.omega_max > 0.0,
            "sin_clamp": 0.0 < self.sin_clamp <= 1.0,
            "overshoot_tol": 0.0 <= self.overshoot_tol < math.pi,
        }
        for name, ok in checks.items():
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and ok):
                raise ControllerError(f"CpgParams.{name} = {value!r} is out of range")
        if self.alpha != self.beta:
            raise ControllerError("CpgParams: alpha must equal beta (exact polar integration)")


@dataclass(frozen=True, eq=False)
class CpgState:
    """Oscillator states (x, y) per leg [-] (read-only arrays, shape (N,))."""

    x: FloatArray
    y: FloatArray

    def __post_init__(self) -> None:
        x = np.array(self.x, dtype=float)
        y = np.array(self.y, dtype=float)
        if x.ndim != 1 or x.shape != y.shape or x.size == 0:
            raise ControllerError(f"CpgState: x, y must be (N,) arrays, got {x.shape}, {y.shape}")
        if not (np.isfinite(x).all() and np.isfinite(y).all()):
            raise ControllerError("CpgState: x, y must be finite")
        x.flags.writeable = False
        y.flags.writeable = False
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "y", y)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CpgState):
            return NotImplemented
        return bool(np.array_equal(self.x, other.x) and np.array_equal(self.y, other.y))

    __hash__ = None  # type: ignore[assignment]

    def __getattr__(self, name: str) -> FloatArray:
        """x, y of a hot-path state are built on first use (see ``_from_lists``)."""
        if name in ("x", "y") and self._materialise():
            return self.__dict__[name]  # type: ignore[no-any-return]
        raise AttributeError(name)

    def _materialise(self) -> bool:
        """Turn pending lists into read-only arrays; False if there were none."""
        pending = self.__dict__.pop("_pending", None)
        if pending is None:
            return False
        block = np.array(pending)  # one allocation; rows are views
        block.flags.writeable = False
        self.__dict__.update(theta=block[0], r=block[1], x=block[2], y=block[3])
        return True

    @cached_property
    def theta(self) -> FloatArray:
        """(N,) phases [rad] in [0, 2pi)."""
        if self._materialise():
            return self.__dict__["theta"]  # type: ignore[no-any-return]
        return wrap_phase(np.arctan2(self.y, self.x))

    @cached_property
    def r(self) -> FloatArray:
        """(N,) amplitudes [-]."""
        if self._materialise():
            return self.__dict__["r"]  # type: ignore[no-any-return]
        return np.hypot(self.x, self.y)

    @property
    def num_legs(self) -> int:
        """N."""
        lists = self.__dict__.get("_lists")
        return len(lists[0]) if lists is not None else int(self.x.size)

    @classmethod
    def at_phases(cls, theta: FloatArray | float, r: FloatArray | float = 1.0) -> CpgState:
        """State with the given phases [rad] and amplitudes (broadcast)."""
        theta_arr, r_arr = np.broadcast_arrays(
            np.atleast_1d(np.asarray(theta, dtype=float)), np.asarray(r, dtype=float)
        )
        if np.any(r_arr <= 0.0):
            raise ControllerError("CpgState.at_phases: r must be > 0")
        return cls._from_polar(wrap_phase(theta_arr), r_arr.astype(float))

    @classmethod
    def _from_polar(cls, theta: FloatArray, r: FloatArray) -> CpgState:
        """Build from polar arrays, caching them (theta already wrapped)."""
        state = cls(r * np.cos(theta), r * np.sin(theta))
        state.__dict__["theta"] = theta
        state.__dict__["r"] = r
        return state

    @classmethod
    def _from_lists(
        cls, theta: list[float], r: list[float], x: list[float], y: list[float]
    ) -> CpgState:
        """Hot-path constructor from trusted, consistent lists (no validation).

        The arrays are built lazily on first access, so a propose/commit
        chain that never reads them (e.g. :meth:`Cpg.predict`) stays cheap.
        """
        state = object.__new__(cls)
        state.__dict__.update(_pending=(theta, r, x, y), _lists=(theta, r))
        return state

    def _polar_lists(self) -> tuple[list[float], list[float]]:
        """(theta, r) as float lists (cached)."""
        lists = self.__dict__.get("_lists")
        if lists is None:
            lists = (self.theta.tolist(), self.r.tolist())
            self.__dict__["_lists"] = lists
        return lists  # type: ignore[no-any-return]


def mask_state(proposed: CpgState, current: CpgState, enabled: BoolArray) -> CpgState:
    """Legs where ``enabled`` take ``proposed``, the others keep ``current``."""
    mask = np.asarray(enabled, dtype=bool)
    if mask.shape != proposed.x.shape:
        raise ControllerError(f"enabled mask shape {mask.shape} != {proposed.x.shape}")
    return CpgState._from_polar(
        np.where(mask, proposed.theta, current.theta), np.where(mask, proposed.r, current.r)
    )


def foot_positions(
    state: CpgState,
    nominal_feet_in_body: FloatArray,
    stride_length_m: float,
    clearance_m: float,
    mu: float = 1.0,
) -> FloatArray:
    """(N, 3) foot positions in the body frame [m] (ERRATA task-space map).

    p = nominal - (L/2)(x/sqrt(mu)) x_hat + h max(y, 0)/sqrt(mu) z_hat: at
    theta = 0 (liftoff) the foot is at the rear, at pi at the front, and a
    stance foot (y <= 0) stays at the nominal height while moving backward.
    """
    feet = np.array(nominal_feet_in_body, dtype=float)
    if feet.shape != (state.num_legs, 3):
        raise ControllerError(f"nominal feet shape {feet.shape} != ({state.num_legs}, 3)")
    scale = 1.0 / math.sqrt(mu)
    feet[:, 0] -= 0.5 * stride_length_m * scale * state.x
    feet[:, 2] += clearance_m * scale * np.maximum(state.y, 0.0)
    return feet


# ---------------------------------------------------------------- stateful CPG


@dataclass(frozen=True)
class TransitionStatus:
    """A running gait transition.

    Attributes:
        start_s: CPG time at the request [s].
        duration_s: requested duration [s].
        target: "closest-point" or "keyframe".
        tau: destination cycle fraction tau* in [0, 1).
        destination: destination gait name.
        progress: elapsed / duration in [0, 1].
        keyframe: destination keyframe index for target "keyframe".
        source: the gait name at the request.
    """

    start_s: float
    duration_s: float
    target: str
    tau: float
    destination: str
    progress: float
    keyframe: int | None = None
    source: str = ""


@dataclass
class _Transition:
    """Mutable book-keeping of a transition (private to Cpg)."""

    gait: Gait
    status: TransitionStatus
    plan: _Plan
    elapsed_s: float = 0.0


@dataclass(frozen=True)
class _Target:
    """A target phase vector with its held legs, as arrays and as lists."""

    kappa: FloatArray
    held: BoolArray
    kappa_list: list[float]
    active_list: list[bool]
    _cache: dict[float, list[float]]

    @classmethod
    def of(cls, kappa: FloatArray, previous: FloatArray) -> _Target:
        """Held legs: the same phase in ``previous`` and ``kappa``."""
        kappa = np.array(kappa, dtype=float)
        kappa.flags.writeable = False
        held = np.abs(wrap_to_pi(kappa - previous)) < _HELD_TOL
        return cls(kappa, held, kappa.tolist(), (~held).tolist(), {})

    def stance_integrals(self, k: _Consts) -> list[float]:
        """Per leg G(kappa - pi) for stance targets, -1 for swing ones (cached per c)."""
        cached = self._cache.get(k.c)
        if cached is None:
            cached = [
                _stance_scalar(q - math.pi, k) if q > math.pi else -1.0 for q in self.kappa_list
            ]
            self._cache[k.c] = cached
        return cached


class _Plan(NamedTuple):
    """The target of one update (private): target, time left [s], keyframe index.

    A NamedTuple: built on every update, so it must be cheap.
    """

    target: _Target
    time_left_s: float
    keyframe: int | None = None


@dataclass(frozen=True)
class _GaitTable:
    """Per-gait constants for the hot path."""

    times: list[float]
    targets: tuple[_Target, ...]
    period_s: float
    nominal_omega: float

    @classmethod
    def of(cls, gait: Gait) -> _GaitTable:
        """Targets (held: row k equals row k-1) and 2pi/period [rad/s]."""
        rows = gait.keyframes
        targets = tuple(_Target.of(rows[k], rows[k - 1]) for k in range(len(rows)))
        return cls(gait.times.tolist(), targets, gait.period_s, TWO_PI / gait.period_s)


@dataclass(frozen=True)
class _Consts:
    """Scalars of the hot path derived from CpgParams."""

    lam: float
    gamma: float
    c: float
    a: float
    b: float
    cos_a: float
    stance_total: float
    tol: float
    omega_max: float
    alpha: float
    mu: float
    feedforward: bool
    cgs: bool

    @classmethod
    def of(cls, p: CpgParams) -> _Consts:
        """Clamp-zone edges a = asin(c), b = pi - a and G(pi) for ``p``."""
        a = math.asin(p.sin_clamp)
        total = 2.0 * (p.sin_clamp * a + math.cos(a))
        return cls(
            p.lam, p.gamma, p.sin_clamp, a, math.pi - a, math.cos(a), total,
            p.overshoot_tol, p.omega_max, p.alpha, p.mu, p.feedforward,
            p.constant_ground_speed,
        )  # fmt: skip


def _stance_scalar(v: float, k: _Consts) -> float:
    """:func:`gaitstudio.cpg_maths._stance_integral` G(v) of one value v in [0, pi] (hot path)."""
    if v <= k.a:
        return k.c * v
    if v <= k.b:
        return k.c * k.a + k.cos_a - math.cos(v)
    return k.c * (k.a + v - k.b) + 2.0 * k.cos_a


def _advance_fast(
    theta: list[float],
    r: list[float],
    plan: _Plan,
    dt: float,
    k: _Consts,
    nominal_omega: float,
) -> tuple[list[float], list[float], list[float], list[float]]:
    """One update of every leg in plain floats (N is small: faster than numpy).

    Same maths as :meth:`Cpg._rates` + :meth:`Cpg._propose_reference`
    (tests check they agree): omega = feedforward + Kuramoto, clipped;
    theta += psi dt capped at the forward distance; exact amplitude step.
    Returns the new (theta, r, x, y) lists.
    """
    target = plan.target
    kappa, active = target.kappa_list, target.active_list
    kappa_g = target.stance_integrals(k)
    lam, gamma, c, tol_edge = k.lam, k.gamma, k.c, TWO_PI - k.tol
    omega_max, feedforward, cgs = k.omega_max, k.feedforward, k.cgs
    pi = math.pi
    sin = math.sin
    se: list[float] = []
    ce: list[float] = []
    sum_s = sum_c = 0.0
    if lam > 0.0:
        for t, q, act in zip(theta, kappa, active, strict=True):
            e = t - q
            e_s, e_c = sin(e), math.cos(e)
            se.append(e_s)
            ce.append(e_c)
            if act:
                sum_s += e_s
                sum_c += e_c
    time_left = plan.time_left_s
    inv_p = 1.0 / (time_left if time_left > dt else dt)
    decay = math.exp(-2.0 * k.alpha * k.mu * dt)
    mu = k.mu
    r_min2 = _R_MIN * _R_MIN
    ca, cos_a, stance_total, a_edge, b_edge = c * k.a, k.cos_a, k.stance_total, k.a, k.b
    if not se:
        se = ce = [0.0] * len(theta)
    out_t: list[float] = []
    out_r: list[float] = []
    out_x: list[float] = []
    out_y: list[float] = []
    for th, ri, q, act, g_q, e_s, e_c in zip(theta, r, kappa, active, kappa_g, se, ce, strict=True):
        s = sin(th)
        om = lam * (sum_s * e_c - sum_c * e_s) if s > 0.0 and act else 0.0
        back = 0.0
        if feedforward:
            d = (q - th) % TWO_PI
            if d > tol_edge:
                if not act:
                    back = TWO_PI - d  # a held leg just past its target settles back
                d = 0.0
            elif d > 0.0:
                if cgs:
                    # warped distance W(q) - W(th) (G inlined), one cycle added on wrap
                    if th <= pi:
                        w_th = th
                    else:
                        v = th - pi
                        if v <= a_edge:
                            g = c * v
                        elif v <= b_edge:
                            g = ca + cos_a - math.cos(v)
                        else:
                            g = c * (a_edge + v - b_edge) + 2.0 * cos_a
                        w_th = pi + ri * g / gamma
                    dw = (q if g_q < 0.0 else pi + ri * g_q / gamma) - w_th
                    if dw < 0.0:
                        dw += pi + ri * stance_total / gamma
                    om += dw * inv_p
                else:
                    om += d * inv_p
        else:
            d = math.inf
            if act:
                om += nominal_omega
        if om < 0.0:
            om = 0.0
        elif om > omega_max:
            om = omega_max
        if cgs and s <= 0.0:
            om = om * gamma / ((ri if ri > _R_MIN else _R_MIN) * (-s if -s > c else c))
        adv = om * dt
        if back > 0.0:
            step = max(back * inv_p, _SETTLE_RATE) * dt
            th_new = (th - (step if step < back else back)) % TWO_PI
        else:
            th_new = (th + (adv if adv < d else d)) % TWO_PI
        u = ri * ri
        if abs(u - mu) > 1e-15 * mu:  # on the limit cycle the exact step is the identity
            if u < r_min2:
                u = r_min2
            ri = math.sqrt(mu * u / (u + (mu - u) * decay))
        out_t.append(th_new)
        out_r.append(ri)
        out_x.append(ri * math.cos(th_new))
        out_y.append(ri * sin(th_new))
    return out_t, out_r, out_x, out_y


def _check_dt(dt: float) -> float:
    """A time step [s]: finite and > 0."""
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
        raise ControllerError(f"time step must be finite and > 0 [s], got {dt!r}")
    return float(dt)


class Cpg:
    """The keyframe CPG: the only mutable CPG state (state, gait clock, transition).

    ``step(dt, enabled)`` = ``propose(dt)`` + mask + ``commit``; the
    controller runs its stability search between propose and commit. The
    gait clock ``clock_s`` in [0, period) picks the target keyframe (see
    :func:`target_of`); ``hold_clock`` pauses it (and a running
    transition's timer), so time left does not shrink while held.
    """

    def __init__(
        self,
        gait: Gait,
        params: CpgParams | None = None,
        state: CpgState | None = None,
        clock_s: float = 0.0,
    ):
        """``state`` defaults to every leg at 3pi/2 (mid-stance) on the limit
        cycle; ``clock_s`` [s] is the initial gait clock (taken mod period)."""
        self._params = CpgParams() if params is None else params
        if not isinstance(self._params, CpgParams):
            raise ControllerError("Cpg: params must be a CpgParams")
        self._consts = _Consts.of(self._params)
        self._gait = gait
        self._table = _GaitTable.of(gait)
        if state is None:
            state = CpgState.at_phases(
                np.full(gait.num_legs, START_PHASE), math.sqrt(self._params.mu)
            )
        self._check_legs(state.num_legs, "state")
        self._state = state
        if not math.isfinite(clock_s):
            raise ControllerError(f"Cpg: clock_s must be finite, got {clock_s}")
        self._clock_s = float(clock_s) % gait.period_s
        self._time_s = 0.0
        self._transition: _Transition | None = None
        self._plan_cache: _Plan | None = None
        self.hold_clock = False

    # ------------------------------------------------------------ accessors

    @property
    def params(self) -> CpgParams:
        """The parameters; assign a new CpgParams (e.g. dataclasses.replace)."""
        return self._params

    @params.setter
    def params(self, params: CpgParams) -> None:
        if not isinstance(params, CpgParams):
            raise ControllerError("Cpg.params must be a CpgParams")
        self._params = params
        self._consts = _Consts.of(params)

    @property
    def state(self) -> CpgState:
        """The committed oscillator state."""
        return self._state

    @property
    def gait(self) -> Gait:
        """The current gait (the destination becomes current when a transition ends)."""
        return self._gait

    @property
    def clock_s(self) -> float:
        """Gait clock [s] in [0, period)."""
        return self._clock_s

    @property
    def time_s(self) -> float:
        """Committed CPG time since construction [s]."""
        return self._time_s

    @property
    def transition_destination(self) -> str | None:
        """Name of the running transition's destination gait, or None (cheap:
        :attr:`transition` builds a status)."""
        tr = self._transition
        return None if tr is None else tr.status.destination

    @property
    def transition(self) -> TransitionStatus | None:
        """Status of the running transition, or None."""
        tr = self._transition
        if tr is None:
            return None
        duration = tr.status.duration_s
        progress = 1.0 if duration <= 0.0 else min(tr.elapsed_s / duration, 1.0)
        return dataclasses.replace(tr.status, progress=progress)

    @property
    def target_phases(self) -> FloatArray:
        """(N,) phases [rad] the CPG is heading for now."""
        return self._plan().target.kappa

    @property
    def target_keyframe(self) -> int | None:
        """Index of the target keyframe of the current gait (None in a transition)."""
        return self._plan().keyframe

    @property
    def time_left_s(self) -> float:
        """Time left [s] until the target (keyframe or transition end)."""
        return self._plan().time_left_s

    def _check_legs(self, count: int, what: str) -> None:
        """Refuse a state or gait with another number of legs."""
        if count != self._gait.num_legs:
            raise ControllerError(f"{what} has {count} legs, the CPG has {self._gait.num_legs}")

    # ------------------------------------------------------------ the update

    def _plan(self) -> _Plan:
        """Target phases, held legs and time left for the next update (cached).

        The cache is dropped whenever the clock, the gait or the transition
        changes (:meth:`_invalidate`).
        """
        plan = self._plan_cache
        if plan is not None:
            return plan
        tr = self._transition
        if tr is not None:
            plan = _Plan(tr.plan.target, tr.status.duration_s - tr.elapsed_s)
        else:
            table = self._table
            k, left = target_in_times(table.times, table.period_s, self._clock_s / table.period_s)
            plan = _Plan(table.targets[k], left, k)
        self._plan_cache = plan
        return plan

    def _invalidate(self) -> None:
        """Forget the cached plan (clock, gait or transition changed)."""
        self._plan_cache = None

    def _rates(
        self, state: CpgState, plan: _Plan, dt: float
    ) -> tuple[FloatArray, FloatArray | None]:
        """(dtheta/dt = psi [rad/s], forward distance to target [rad] or None)."""
        p = self._params
        theta, r = state.theta, state.r
        kappa = plan.target.kappa
        active = ~plan.target.held
        omega: FloatArray
        if p.lam > 0.0:
            omega = kuramoto_term(theta, kappa, np.sin(theta) > 0.0, p.lam, active)
        else:
            omega = np.zeros_like(theta)
        fd: FloatArray | None = None
        if p.feedforward:
            fd = forward_distance(theta, kappa, p.overshoot_tol)
            d = fd
            if p.constant_ground_speed:
                d = warped_from_forward_distance(theta, kappa, fd, r, p.gamma, p.sin_clamp)
            omega = omega + d / max(plan.time_left_s, dt)
        else:
            omega = omega + np.where(active, self._table.nominal_omega, 0.0)
        omega = np.clip(omega, 0.0, p.omega_max)
        rate = psi(omega, theta, r, p.gamma, p.sin_clamp, p.constant_ground_speed)
        return rate, fd

    def derivative(self, dt_s: float = 0.001) -> FloatArray:
        """(N,) dtheta/dt [rad/s] now (time left clamped to >= ``dt_s``)."""
        return self._rates(self._state, self._plan(), _check_dt(dt_s))[0]

    def propose(self, dt: float) -> CpgState:
        """The state after a full update of every leg by ``dt`` [s], not committed.

        theta += psi dt (capped at the remaining forward distance when the
        feedforward is on, so no leg steps past its target), r by the exact
        amplitude solution.
        """
        dt = _check_dt(dt)
        theta, r = self._state._polar_lists()
        return CpgState._from_lists(
            *_advance_fast(theta, r, self._plan(), dt, self._consts, self._table.nominal_omega)
        )

    def _propose_reference(self, dt: float) -> CpgState:
        """:meth:`propose` written with the vectorised pure functions (reference)."""
        dt = _check_dt(dt)
        state = self._state
        rate, fd = self._rates(state, self._plan(), dt)
        advance = rate * dt
        p = self._params
        if fd is not None:
            advance = np.minimum(advance, fd)
            plan = self._plan()
            ahead = TWO_PI - wrap_phase(plan.target.kappa - state.theta)
            settle = plan.target.held & (ahead > 0.0) & (ahead < p.overshoot_tol)
            back = np.minimum(
                ahead, np.maximum(ahead / max(plan.time_left_s, dt), _SETTLE_RATE) * dt
            )
            advance = np.where(settle, -back, advance)
        return CpgState._from_polar(
            wrap_phase(state.theta + advance), amplitude_step(state.r, dt, p.alpha, p.mu)
        )

    def commit(self, state: CpgState, dt: float, advance_clock: bool = True) -> None:
        """Accept ``state`` (e.g. a proposal with some legs masked) after ``dt`` [s].

        The gait clock (or the transition timer) advances by ``dt`` unless
        ``advance_clock`` is False or ``hold_clock`` is set.
        """
        dt = _check_dt(dt)
        self._check_legs(state.num_legs, "state")
        self._state = state
        self._time_s += dt
        if advance_clock and not self.hold_clock:
            self._advance_clock(dt)

    def step(self, dt: float, enabled: BoolArray | None = None) -> CpgState:
        """propose + mask + commit; disabled legs keep their (x, y)."""
        proposed = self.propose(dt)
        if enabled is not None:
            proposed = mask_state(proposed, self._state, enabled)
        self.commit(proposed, dt)
        return proposed

    def _advance_clock(self, dt: float) -> None:
        """Advance the gait clock or the transition timer; finish transitions."""
        self._plan_cache = None
        tr = self._transition
        if tr is None:
            period = self._gait.period_s
            self._clock_s = (self._clock_s + dt) % period
            return
        tr.elapsed_s += dt
        overshoot = tr.elapsed_s - tr.status.duration_s
        if overshoot >= -1e-12:
            self._gait = tr.gait
            self._table = _GaitTable.of(tr.gait)
            period = tr.gait.period_s
            self._clock_s = (tr.status.tau * period + max(overshoot, 0.0)) % period
            self._transition = None

    def predict(self, until_s: float, dt_s: float = 0.01) -> CpgState:
        """State ``until_s`` [s] ahead (horizon from now), played on a copy.

        No stability search, all legs enabled, the clock runs (hold_clock
        ignored); steps of ``dt_s`` [s] with a shorter last step.
        """
        dt_s = _check_dt(dt_s)
        if not (math.isfinite(until_s) and until_s >= 0.0):
            raise ControllerError(f"predict: horizon must be finite and >= 0 [s], got {until_s}")
        twin = copy.copy(self)
        if self._transition is not None:
            twin._transition = dataclasses.replace(self._transition)
        twin.hold_clock = False
        remaining = float(until_s)
        while remaining > 1e-12:
            h = min(dt_s, remaining)
            twin.commit(twin.propose(h), h)
            remaining -= h
        return twin._state

    # ------------------------------------------------------------ gait changes

    def set_gait(self, gait: Gait) -> None:
        """Switch immediately, keeping the clock at the same cycle fraction.

        Cancels a running transition.
        """
        self._check_legs(gait.num_legs, f"gait {gait.name}")
        fraction = self._clock_s / self._gait.period_s
        self._gait = gait
        self._table = _GaitTable.of(gait)
        self._clock_s = (fraction * gait.period_s) % gait.period_s
        self._transition = None
        self._invalidate()

    def request_transition(
        self, gait: Gait, duration_s: float, target: str | int = CLOSEST_POINT
    ) -> TransitionStatus:
        """Start a transition to ``gait`` lasting ``duration_s`` [s] (>= 0).

        ``target``: "closest-point" picks tau* by :func:`closest_point` from
        the current phases; an int k picks the destination's keyframe k
        (tau* = its time). The CPG then heads for ``gait.phases_at(tau*)``
        with time left = duration - elapsed; at the end the gait becomes
        ``gait`` with its clock at tau* * period. A new request replaces a
        running one, starting from the current state.
        """
        self._check_legs(gait.num_legs, f"gait {gait.name}")
        if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s)):
            raise ControllerError(
                f"transition duration must be a finite number [s], got {duration_s!r}"
            )
        if duration_s < 0.0:
            raise ControllerError(f"transition duration must be >= 0 [s], got {duration_s}")
        keyframe: int | None = None
        if isinstance(target, str):
            if target != CLOSEST_POINT:
                raise ControllerError(
                    f"transition target must be '{CLOSEST_POINT}' or a keyframe index"
                )
            tau, _ = closest_point(gait, self._state.theta, self._params.overshoot_tol)
            kind = CLOSEST_POINT
        elif isinstance(target, (int, np.integer)) and not isinstance(target, bool):
            keyframe = int(target)
            if not 0 <= keyframe < gait.num_keyframes:
                raise ControllerError(
                    f"gait {gait.name} has keyframes 0..{gait.num_keyframes - 1}, got {keyframe}"
                )
            tau = float(gait.times[keyframe])
            kind = "keyframe"
        else:
            raise ControllerError(f"transition target must be '{CLOSEST_POINT}' or an int")
        previous = self._plan().target.kappa
        target_phases = _Target.of(np.array(gait.phases_at(tau), dtype=float), previous)
        status = TransitionStatus(
            start_s=self._time_s,
            duration_s=float(duration_s),
            target=kind,
            tau=tau,
            destination=gait.name,
            progress=0.0,
            keyframe=keyframe,
            source=self._gait.name,
        )
        self._transition = _Transition(gait, status, _Plan(target_phases, float(duration_s)))
        self._invalidate()
        return status


__all__ = [
    "CLOSEST_POINT",
    "START_PHASE",
    "TWO_PI",
    "Cpg",
    "CpgParams",
    "CpgState",
    "TransitionStatus",
    "amplitude_step",
    "closest_point",
    "feedforward_term",
    "foot_positions",
    "forward_distance",
    "hopf_derivative",
    "kuramoto_term",
    "mask_state",
    "phases_at_many",
    "psi",
    "target_of",
    "warped_cycle",
    "warped_distance",
    "warped_phase",
    "wrap_phase",
    "wrap_to_pi",
]
