"""CPG parameters and oscillator state (see :mod:`gaitstudio.cpg.generator` for the model).

:class:`CpgParams` (validated, frozen), :class:`CpgState` (read-only
Cartesian (x, y) per leg, polar views cached), :func:`mask_state` and the
task-space map :func:`foot_positions`. Re-exported by :mod:`gaitstudio.cpg.generator`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from gaitstudio.cpg.maths import wrap_phase
from gaitstudio.defaults import DEFAULT_FEEDFORWARD, DEFAULT_LAMBDA, FEEDFORWARD_CHOICES
from gaitstudio.errors import ControllerError
from gaitstudio.gait.model import BoolArray, FloatArray

#: The feedforward term's distance rules (:attr:`CpgParams.feedforward`).
FEEDFORWARD_RULES = (*FEEDFORWARD_CHOICES, "off")


@dataclass(frozen=True)
class CpgParams:
    """CPG parameters (project defaults; the paper gives only gamma).

    Attributes:
        lam: Kuramoto gain lambda [rad/s] (Table II sweeps 0-25; default
            :data:`gaitstudio.defaults.DEFAULT_LAMBDA`, 2).
        alpha: Hopf amplitude gain [1/s]; 10 brings r from 0.2 or 2 to
            within 1% of sqrt(mu) in ~0.3 s.
        beta: must equal alpha (polar integration is exact only then).
        mu: squared amplitude of the limit cycle (1: unit circle).
        gamma: eq. (8) normalisation (0.65 ~ 2/pi keeps the stance duration
            ~pi/omega).
        omega_max: bound of omega [rad/s], 8 pi: 3.2 x the fastest nominal
            library speed (the wave gait swings pi in 0.4 s = 2.5 pi rad/s),
            so a late leg can still catch up on time. At 4 pi the strong
            Kuramoto pull of lambda 25 held tripod's swing legs back and the
            bound kept them from closing the gap in the last milliseconds:
            they landed 0.0243 rad short of every keyframe, more than the
            0.02 rad coupling test (certify, 30 pairs x 8 phases at lambda
            25: 29 uncoupled runs at 4 pi, 1 at 8 pi; failing runs at
            lambda 2: 101 against 99, in physics: 80 against 79). After
            0.001 s transitions between the 20 ordered pairs of tripod,
            wave, tetrapod, quadruped and hind (4 trigger phases each) the
            CPG couples within 0.68 destination cycles (4 pi: 0.76; 3 pi:
            1.06). A gait faster than omega_max cannot be tracked: raise it
            for such gaits.
        sin_clamp: lower bound c of |sin theta| in psi. 0.2 bounds psi to
            gamma/(r c) = 3.25 omega, and in the ~0.2 rad clamp zones at
            touchdown and liftoff the foot speed falls linearly to zero
            (a soft touchdown) instead of an infinite angular speed.
        feedforward: the feedforward term's distance rule. "forward"
            (default, ERRATA): the forward distance to the target over the
            time left, so a leg only moves forward and a leg just ahead of
            its target goes round the cycle. "signed" (the paper's printed
            (kappa_i - theta_i) / P): a leg up to
            :data:`~gaitstudio.cpg.maths.SIGNED_REACH_RAD` (pi / 2) ahead
            gets a negative term and, omega kept within [0, omega_max],
            waits for its target instead of running backwards. "off":
            every walking leg gets the nominal 2 pi / period plus Kuramoto
            feedback (the paper's "feedback only" comparison). True /
            False are taken as "forward" / "off".
        constant_ground_speed: use psi of eq. (8); off, psi = omega and the
            warp is the identity.
        overshoot_tol: a target at most this far *behind* theta [rad]
            counts as reached (forward distance 0): the leg waits instead of
            looping 2 pi.
        min_swing_omega: least omega [rad/s] of a leg in the air with its
            target ahead (with the feedforward on; 0: none, the paper's
            rule). Without it a swing leg whose target lies just past
            touchdown gets a tiny feedforward and hovers mm above the
            ground for hundreds of ms, and the Kuramoto pull of legs that
            wait clips a swing leg's omega to 0 so it never lands (hind ->
            tripod deadlocked on three feet, issue 21). 2 rad/s is below
            every library gait's nominal swing rate (>= 5 rad/s), so
            walking on schedule is unchanged.
    """

    lam: float = DEFAULT_LAMBDA
    alpha: float = 10.0
    beta: float = 10.0
    mu: float = 1.0
    gamma: float = 0.65
    omega_max: float = 8.0 * math.pi
    sin_clamp: float = 0.2
    feedforward: str = DEFAULT_FEEDFORWARD
    constant_ground_speed: bool = True
    overshoot_tol: float = 0.05
    min_swing_omega: float = 2.0

    def __post_init__(self) -> None:
        if self.feedforward is True or self.feedforward is False:  # the former flag
            object.__setattr__(self, "feedforward", "forward" if self.feedforward else "off")
        if self.feedforward not in FEEDFORWARD_RULES:
            raise ControllerError(
                f"CpgParams.feedforward = {self.feedforward!r}: expected one of "
                + ", ".join(FEEDFORWARD_RULES)
            )
        checks = {
            "lam": self.lam >= 0.0,
            "alpha": self.alpha > 0.0,
            "beta": self.beta > 0.0,
            "mu": self.mu > 0.0,
            "gamma": self.gamma > 0.0,
            "omega_max": self.omega_max > 0.0,
            "sin_clamp": 0.0 < self.sin_clamp <= 1.0,
            "overshoot_tol": 0.0 <= self.overshoot_tol < math.pi,
            "min_swing_omega": 0.0 <= self.min_swing_omega <= self.omega_max,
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

    @cached_property
    def theta(self) -> FloatArray:
        """(N,) phases [rad] in [0, 2pi)."""
        return wrap_phase(np.arctan2(self.y, self.x))

    @cached_property
    def r(self) -> FloatArray:
        """(N,) amplitudes [-]."""
        return np.hypot(self.x, self.y)

    @property
    def num_legs(self) -> int:
        """N."""
        return int(self.x.size)

    @classmethod
    def at_phases(cls, theta: FloatArray | float, r: FloatArray | float = 1.0) -> CpgState:
        """State with the given phases [rad] and amplitudes (broadcast)."""
        theta_arr = np.atleast_1d(np.asarray(theta, dtype=float))
        r_arr = np.asarray(r, dtype=float)
        # (broadcast_arrays costs ~25 us: only when a scalar fill will not do)
        if r_arr.ndim == 0:
            r_arr = np.full(theta_arr.shape, float(r_arr))
        elif r_arr.shape != theta_arr.shape:
            theta_arr, r_arr = np.broadcast_arrays(theta_arr, r_arr)
        if (r_arr <= 0.0).any():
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
    def from_block(cls, block: FloatArray) -> CpgState:
        """Hot-path constructor from a trusted (4, N) block of consistent rows
        theta, r, x, y (no validation; the rows become read-only views)."""
        block.flags.writeable = False
        state = object.__new__(cls)
        state.__dict__.update(theta=block[0], r=block[1], x=block[2], y=block[3], _block=block)
        return state

    def block(self) -> FloatArray:
        """A new, writable (4, N) block of the rows theta, r, x, y (as
        :meth:`from_block` takes it)."""
        block = self.__dict__.get("_block")
        if block is not None:
            return np.array(block)
        return np.array([self.theta, self.r, self.x, self.y], float)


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
    _add_task_offsets(feet, state.x, state.y, stride_length_m, clearance_m, mu)
    return feet


def foot_positions_at_phases(
    theta: FloatArray,
    nominal_feet_in_body: FloatArray,
    stride_length_m: float,
    clearance_m: float,
    mu: float = 1.0,
) -> FloatArray:
    """(..., N, 3) feet [m] of the phases ``theta`` (..., N) [rad] on the limit
    cycle (r = sqrt(mu)): :func:`foot_positions` of
    ``CpgState.at_phases(theta, sqrt(mu))`` for many phase rows at once."""
    theta = wrap_phase(np.asarray(theta, dtype=float))
    nominal = np.asarray(nominal_feet_in_body, dtype=float)
    if theta.shape[-1:] != nominal.shape[:1] or nominal.shape[1:] != (3,):
        raise ControllerError(f"nominal feet shape {nominal.shape} != ({theta.shape[-1]}, 3)")
    r = math.sqrt(mu)
    feet = np.array(np.broadcast_to(nominal, (*theta.shape, 3)))
    _add_task_offsets(feet, r * np.cos(theta), r * np.sin(theta), stride_length_m, clearance_m, mu)
    return feet


def _add_task_offsets(
    feet: FloatArray, x: FloatArray, y: FloatArray, stride_m: float, clearance_m: float, mu: float
) -> None:
    """The ERRATA map's offsets, added in place to nominal ``feet`` (..., 3)."""
    scale = 1.0 / math.sqrt(mu)
    feet[..., 0] -= 0.5 * stride_m * scale * x
    feet[..., 2] += clearance_m * scale * np.maximum(y, 0.0)
