"""The CPG update composed from the vectorised pure functions of
:mod:`gaitstudio.cpg.maths`: the reference the compiled update
(``cpg.scalar._advance_kernel``, what :meth:`gaitstudio.cpg.generator.Cpg.propose`
runs) is tested against, to 1e-12 (``tests/cpg/test_cpg.py``).
"""

from __future__ import annotations

import numpy as np

from gaitstudio.cpg.maths import (
    TWO_PI,
    amplitude_step,
    forward_distance,
    kuramoto_term,
    psi,
    target_behind,
    warped_cycle,
    warped_from_forward_distance,
    wrap_phase,
)
from gaitstudio.cpg.scalar import _SETTLE_RATE, _Target
from gaitstudio.cpg.state import CpgParams, CpgState
from gaitstudio.gait.model import FloatArray


def reference_rates(
    theta: FloatArray,
    r: FloatArray,
    target: _Target,
    time_left_s: float,
    dt: float,
    p: CpgParams,
    nominal_omega: float,
) -> tuple[FloatArray, FloatArray | None]:
    """(dtheta/dt = psi [rad/s], forward distance to the target [rad] or
    None without the feedforward) of phases ``theta`` and amplitudes ``r``
    (N,) heading for ``target`` in ``time_left_s`` [s] (clamped to >= dt)."""
    kappa = target.kappa
    active = ~target.held
    omega: FloatArray
    if p.lam > 0.0:
        omega = kuramoto_term(theta, kappa, np.sin(theta) > 0.0, p.lam, active)
    else:
        omega = np.zeros_like(theta)
    fd: FloatArray | None = None
    if p.feedforward != "off":
        fd = forward_distance(theta, kappa, p.overshoot_tol)
        d = fd
        cycle: FloatArray | float = TWO_PI
        if p.constant_ground_speed:
            d = warped_from_forward_distance(theta, kappa, fd, r, p.gamma, p.sin_clamp)
            cycle = warped_cycle(r, p.gamma, p.sin_clamp)
        # signed: a target a little behind is reached by waiting
        signed = p.feedforward == "signed"
        behind = target_behind(fd) if signed else np.zeros_like(fd, bool)
        d = np.where(behind, d - cycle, d)
        omega = omega + d / max(time_left_s, dt)
        lagging = (np.sin(theta) > 0.0) & active & (fd > 0.0) & ~behind
        omega = np.where(lagging, np.maximum(omega, p.min_swing_omega), omega)
    else:
        omega = omega + np.where(active, nominal_omega, 0.0)
    omega = np.clip(omega, 0.0, p.omega_max)
    rate = psi(omega, theta, r, p.gamma, p.sin_clamp, p.constant_ground_speed)
    return rate, fd


def reference_update(
    theta: FloatArray,
    r: FloatArray,
    target: _Target,
    time_left_s: float,
    dt: float,
    p: CpgParams,
    nominal_omega: float,
) -> CpgState:
    """Every leg's update by ``dt`` [s]: theta += psi dt, capped at the
    forward distance (a held leg just past its target settles back), r by
    the exact amplitude step."""
    rate, fd = reference_rates(theta, r, target, time_left_s, dt, p, nominal_omega)
    advance = rate * dt
    if fd is not None:
        advance = np.minimum(advance, fd)
        ahead = TWO_PI - wrap_phase(target.kappa - theta)
        settle = target.held & (ahead > 0.0) & (ahead < p.overshoot_tol)
        back = np.minimum(ahead, np.maximum(ahead / max(time_left_s, dt), _SETTLE_RATE) * dt)
        advance = np.where(settle, -back, advance)
    return CpgState._from_polar(wrap_phase(theta + advance), amplitude_step(r, dt, p.alpha, p.mu))


__all__ = ["reference_rates", "reference_update"]
