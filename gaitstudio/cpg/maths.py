"""Pure maths of the keyframe CPG (see :mod:`gaitstudio.cpg.generator` for the model).

Phase wrapping, the Hopf amplitude step, psi (eq. 8, constant grounded foot
speed), the warped phase that makes the feedforward arrive on time, the
feedforward and Kuramoto terms (eq. 5), and the gait-clock scheduling of
targets. Vectorised over legs; no state. :class:`gaitstudio.cpg.generator.Cpg` runs
the same maths as one compiled loop on its hot path
(:mod:`gaitstudio.cpg.scalar`) and the tests check both agree.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from numpy.typing import NDArray

from gaitstudio.errors import ControllerError
from gaitstudio.gait.model import BoolArray, FloatArray, Gait

TWO_PI = 2.0 * math.pi
_R_MIN = 1e-6
"""Smallest amplitude used in divisions (an oscillator at the origin)."""
#: The signed feedforward's reach back [rad]: a leg at most this far *ahead*
#: of its target waits for it; farther ahead, it goes forward round the
#: cycle. Not pi (the shortest path): every library gait swings a leg
#: exactly pi from one keyframe to the next, and a leg a few mrad short of a
#: keyframe would then take its next step (pi + a few mrad) for "just
#: behind" and wait for ever (steady tripod walked 0.14 m in 8 s instead of
#: ~2 m). pi / 2 keeps every forward step up to 3 pi / 2 forward.
SIGNED_REACH_RAD = 0.5 * math.pi
_CLOCK_EPS = 1e-9
"""Cycle fraction within which a keyframe time counts as reached."""


def wrap_phase(theta: FloatArray | float) -> FloatArray:
    """Phases [rad] wrapped into [0, 2pi) (never 2pi itself)."""
    out = np.mod(np.asarray(theta, dtype=float), TWO_PI)
    return np.where(out >= TWO_PI, 0.0, out) + 0.0


def wrap_to_pi(delta: FloatArray | float) -> FloatArray:
    """Phase differences [rad] wrapped into [-pi, pi)."""
    return wrap_phase(np.asarray(delta, dtype=float) + math.pi) - math.pi


def signed_distance(theta: FloatArray, kappa: FloatArray, tol: float = 0.05) -> FloatArray:
    """The signed feedforward's distance [rad] from ``theta`` to ``kappa``:
    the forward distance (:func:`forward_distance`), less a cycle where
    the target lies at most :data:`SIGNED_REACH_RAD` behind (then negative:
    the leg waits). In (-SIGNED_REACH_RAD, 2 pi - SIGNED_REACH_RAD]."""
    d = forward_distance(theta, kappa, tol)
    return np.where(target_behind(d), d - TWO_PI, d)


def target_behind(forward: FloatArray) -> BoolArray:
    """(N,) legs whose target, at ``forward`` distance [rad] (the
    :func:`forward_distance`), lies at most :data:`SIGNED_REACH_RAD` behind
    them: under the signed feedforward they wait for it."""
    return np.asarray(forward > TWO_PI - SIGNED_REACH_RAD)


def forward_distance(theta: FloatArray, kappa: FloatArray, tol: float = 0.05) -> FloatArray:
    """Forward (increasing) distance [rad] from ``theta`` to ``kappa``, in [0, 2pi).

    A target at most ``tol`` [rad] behind ``theta`` counts as reached (0),
    so a leg exactly at (or just past) its target waits instead of looping.
    """
    d = wrap_phase(np.asarray(kappa, dtype=float) - np.asarray(theta, dtype=float))
    return np.where(d > TWO_PI - tol, 0.0, d)


def hopf_derivative(
    x: FloatArray, y: FloatArray, psi: FloatArray, alpha: float, beta: float, mu: float
) -> tuple[FloatArray, FloatArray]:
    """Cartesian Hopf field (theta increasing): (dx/dt, dy/dt) [1/s].

    dx/dt = alpha (mu - r^2) x - psi y,  dy/dt = beta (mu - r^2) y + psi x.
    """
    g = mu - (np.square(x) + np.square(y))
    return alpha * g * x - psi * y, beta * g * y + psi * x


def amplitude_step(r: FloatArray, dt: float, alpha: float, mu: float) -> FloatArray:
    """Exact solution after ``dt`` [s] of dr/dt = alpha (mu - r^2) r.

    With u = r^2: du/dt = 2 alpha (mu - u) u (logistic), so
    u(dt) = mu u0 / (u0 + (mu - u0) exp(-2 alpha mu dt)).
    """
    u0 = np.maximum(np.square(r), _R_MIN**2)
    e = math.exp(-2.0 * alpha * mu * dt)
    return np.sqrt(mu * u0 / (u0 + (mu - u0) * e))


def psi(
    omega: FloatArray,
    theta: FloatArray,
    r: FloatArray,
    gamma: float = 0.65,
    sin_clamp: float = 0.2,
    constant_ground_speed: bool = True,
) -> FloatArray:
    """Phase rate dtheta/dt [rad/s] of eq. (8).

    Swing (sin theta > 0): omega. Stance: gamma omega / (r max(|sin theta|,
    sin_clamp)), so the foot's horizontal speed r |sin theta| psi is the
    constant gamma omega outside the clamp zones.
    """
    omega = np.asarray(omega, dtype=float)
    if not constant_ground_speed:
        return omega
    s = np.sin(theta)
    scale = gamma / (np.maximum(r, _R_MIN) * np.maximum(np.abs(s), sin_clamp))
    return np.where(s > 0.0, omega, omega * scale)


def _stance_integral(v: FloatArray, sin_clamp: float) -> FloatArray:
    """G(v) = integral_0^v max(sin t, c) dt for v in [0, pi] (closed form)."""
    a = math.asin(sin_clamp)
    b = math.pi - a
    lin = sin_clamp * (np.minimum(v, a) + np.maximum(v - b, 0.0))
    return lin + (math.cos(a) - np.cos(np.clip(v, a, b)))


def warped_cycle(r: FloatArray | float, gamma: float = 0.65, sin_clamp: float = 0.2) -> FloatArray:
    """Length of one cycle in warped phase [rad]: pi + r G(pi) / gamma."""
    a = math.asin(sin_clamp)
    total = 2.0 * (sin_clamp * a + math.cos(a))
    return math.pi + np.asarray(r, dtype=float) * (total / gamma)


def warped_phase(
    theta: FloatArray, r: FloatArray | float = 1.0, gamma: float = 0.65, sin_clamp: float = 0.2
) -> FloatArray:
    """Warped phase W(theta) in [0, warped_cycle) whose rate under psi is omega.

    dW/dtheta = 1 in swing and r max(|sin theta|, c) / gamma in stance, so
    dW/dt = dW/dtheta * psi = omega everywhere. Monotone in theta.
    """
    theta = np.asarray(theta, dtype=float)
    stance = _stance_integral(np.maximum(theta - math.pi, 0.0), sin_clamp)
    return np.minimum(theta, math.pi) + (np.asarray(r, dtype=float) / gamma) * stance


def warped_distance(
    theta: FloatArray,
    kappa: FloatArray,
    r: FloatArray | float = 1.0,
    gamma: float = 0.65,
    sin_clamp: float = 0.2,
    tol: float = 0.05,
) -> FloatArray:
    """Forward distance [rad] from ``theta`` to ``kappa`` in warped phase.

    Zero where :func:`forward_distance` is zero (target reached or within
    ``tol`` behind); else W(kappa) - W(theta), plus one warped cycle when
    the target lies past 2pi.
    """
    theta = np.asarray(theta, dtype=float)
    kappa = np.asarray(kappa, dtype=float)
    return warped_from_forward_distance(
        theta, kappa, forward_distance(theta, kappa, tol), r, gamma, sin_clamp
    )


def warped_from_forward_distance(
    theta: FloatArray,
    kappa: FloatArray,
    fd: FloatArray,
    r: FloatArray | float,
    gamma: float,
    sin_clamp: float,
) -> FloatArray:
    """:func:`warped_distance` given the plain forward distance ``fd`` [rad]."""
    r_arr = np.broadcast_to(np.asarray(r, dtype=float), theta.shape)
    w = warped_phase(
        np.concatenate((theta, kappa)), np.concatenate((r_arr, r_arr)), gamma, sin_clamp
    )
    n = theta.shape[0]
    dw = w[n:] - w[:n]
    dw = np.where(dw < 0.0, dw + warped_cycle(r_arr, gamma, sin_clamp), dw)
    return np.where(fd == 0.0, 0.0, dw)


def feedforward_term(
    theta: FloatArray,
    kappa: FloatArray,
    time_left_s: float,
    r: FloatArray | float = 1.0,
    gamma: float = 0.65,
    sin_clamp: float = 0.2,
    tol: float = 0.05,
    constant_ground_speed: bool = True,
) -> FloatArray:
    """Feedforward angular velocity [rad/s]: forward distance / time left.

    The distance is warped (see :func:`warped_distance`) when
    ``constant_ground_speed``, plain :func:`forward_distance` otherwise.
    ``time_left_s`` [s] must be > 0 (the caller clamps it to >= dt).
    """
    if not time_left_s > 0.0:
        raise ControllerError(f"feedforward_term: time_left_s must be > 0, got {time_left_s}")
    if constant_ground_speed:
        d = warped_distance(theta, kappa, r, gamma, sin_clamp, tol)
    else:
        d = forward_distance(theta, kappa, tol)
    return d / time_left_s


def kuramoto_term(
    theta: FloatArray,
    kappa: FloatArray,
    swing_mask: BoolArray,
    lam: float,
    active: BoolArray | None = None,
) -> FloatArray:
    """Kuramoto feedback [rad/s]: +lam sum_j sin(theta_j - theta_i - dphi_ij).

    dphi_ij = kappa_j - kappa_i. Only legs in ``swing_mask`` (and
    ``active``) receive it; only ``active`` legs j exert it (held legs are
    inactive). Uses sin(e_j - e_i) = sin e_j cos e_i - cos e_j sin e_i with
    e = theta - kappa, so the cost is O(N).
    """
    e = np.asarray(theta, dtype=float) - np.asarray(kappa, dtype=float)
    se, ce = np.sin(e), np.cos(e)
    if active is None:
        sum_s, sum_c = se.sum(), ce.sum()
        receive = swing_mask
    else:
        sum_s, sum_c = se[active].sum(), ce[active].sum()
        receive = swing_mask & active
    return np.where(receive, lam * (sum_s * ce - sum_c * se), 0.0)


def target_of(gait: Gait, fraction: float) -> tuple[int, float]:
    """(target keyframe index, time left [s]) at a cycle fraction.

    The target is the first keyframe whose time is strictly after the
    fraction (within 1e-9 counts as reached), wrapping to keyframe 0 at the
    end of the cycle.
    """
    return target_in_times(gait.times.tolist(), gait.period_s, fraction)


def target_in_times(times: list[float], period_s: float, fraction: float) -> tuple[int, float]:
    """:func:`target_of` on a plain list of keyframe fractions."""
    f = fraction % 1.0
    if f > 1.0 - _CLOCK_EPS:
        f = 0.0
    k = bisect.bisect_right(times, f + _CLOCK_EPS)
    if k >= len(times):
        return 0, (1.0 - f) * period_s
    return k, (times[k] - f) * period_s


def _targets_in_times(
    times: FloatArray, period_s: float, fractions: FloatArray
) -> tuple[NDArray[np.int64], FloatArray]:
    """:func:`target_in_times` of many clock fractions
    (the same arithmetic, element by element): (keyframes, time left [s])."""
    f = np.mod(fractions, 1.0)
    f = np.where(f > 1.0 - _CLOCK_EPS, 0.0, f)
    k = np.searchsorted(times, f + _CLOCK_EPS, side="right")
    last = k >= len(times)
    end = np.where(last, 1.0, times[np.minimum(k, len(times) - 1)])
    return np.where(last, 0, k), (end - f) * period_s


def phases_at_many(gait: Gait, fractions: FloatArray) -> FloatArray:
    """(S, N) nominal phases [rad] at S cycle fractions (:meth:`Gait.phases_at_many`)."""
    return gait.phases_at_many(fractions)


def closest_point(
    gait: Gait, theta: FloatArray, tol: float = 0.05, samples: int = 720, signed: bool = False
) -> tuple[float, float]:
    """Destination cycle fraction tau* closest to the phases ``theta``.

    Minimises sum_i forward_distance(theta_i, phi_i(tau))^2 [rad^2] over a
    grid of ``samples`` fractions refined around the best one; ties (e.g.
    several zero-cost fractions when theta lies on the cycle) go to the
    smallest signed wrapped error. With ``signed`` (the signed feedforward,
    where a leg a little ahead of its target waits), the cost is the
    Euclidean distance of the phases, sum_i signed_distance(theta_i,
    phi_i(tau))^2 (:func:`signed_distance`): the paper's "closest point in
    joint space (by Euclidean distance)" read on the legs' phases, as the
    CPG then travels. Returns (tau*, cost).
    """
    theta = np.asarray(theta, dtype=float)
    grid = np.arange(samples) / samples
    tau, _ = _best_fraction(gait, theta, grid, tol, signed)
    fine = tau + np.linspace(-1.0, 1.0, 81) / samples
    return _best_fraction(gait, theta, np.concatenate((grid, np.mod(fine, 1.0))), tol, signed)


def _best_fraction(
    gait: Gait, theta: FloatArray, taus: FloatArray, tol: float, by_signed: bool = False
) -> tuple[float, float]:
    """Lexicographic minimum of (forward cost, signed cost) over ``taus``
    (``by_signed``: of the signed cost alone)."""
    phases = phases_at_many(gait, taus)
    if by_signed:
        signed = np.sum(np.square(signed_distance(theta[None, :], phases, tol)), axis=1)
        pick = int(np.argmin(signed))
        return float(np.mod(taus[pick], 1.0)), float(signed[pick])
    signed = np.sum(np.square(wrap_to_pi(phases - theta[None, :])), axis=1)
    cost = np.sum(np.square(forward_distance(theta[None, :], phases, tol)), axis=1)
    best = float(cost.min())
    candidates = np.flatnonzero(cost <= best + 1e-12)
    pick = int(candidates[np.argmin(signed[candidates])])
    return float(np.mod(taus[pick], 1.0)), float(cost[pick])
