"""The CPG's hot path, compiled (private to :class:`gaitstudio.cpg.generator.Cpg`).

One update of every leg (:func:`_advance_kernel`, a compiled kernel, see
:mod:`gaitstudio.jit`) with the constants it needs precomputed per gait
(:class:`_GaitTable`) and per parameter set (:class:`_Consts`). N ~ 6 legs
is too small for numpy to pay off; the same maths composed from the
vectorised functions of :mod:`gaitstudio.cpg.maths` is
``cpg.reference.reference_update``, and the tests check both agree to 1e-12.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from gaitstudio.arrays import read_only
from gaitstudio.cpg.maths import _R_MIN, SIGNED_REACH_RAD, TWO_PI, _targets_in_times, wrap_to_pi
from gaitstudio.cpg.state import CpgParams
from gaitstudio.gait.model import BoolArray, FloatArray, Gait
from gaitstudio.jit import B1R, B2R, F1R, F2R, I1R, f8, kernel

#: :attr:`CpgParams.feedforward` as the kernel reads it (``k[11]``).
_FEEDFORWARD_CODES = {"off": 0.0, "forward": 1.0, "signed": 2.0}

_HELD_TOL = 1e-9
"""[rad] previous and target phase closer than this: the leg is held."""
_SETTLE_RATE = 0.5
"""[rad/s] least speed at which a held leg (e.g. a raised one) that is just
past its target (within ``overshoot_tol``) moves back onto it; walking legs
never move backward."""


@dataclass(frozen=True)
class _Target:
    """A target phase vector [rad] with its held legs (read-only arrays)."""

    kappa: FloatArray
    held: BoolArray
    active: BoolArray
    _cache: dict[float, FloatArray]

    @classmethod
    def of(cls, kappa: FloatArray, previous: FloatArray) -> _Target:
        """Held legs: the same phase in ``previous`` and ``kappa``."""
        kappa = np.array(kappa, dtype=float)
        kappa.flags.writeable = False
        held = np.abs(wrap_to_pi(kappa - previous)) < _HELD_TOL
        active = ~held
        held.flags.writeable = False
        active.flags.writeable = False
        return cls(kappa, held, active, {})

    def stance_integrals(self, k: _Consts) -> FloatArray:
        """Per leg G(kappa - pi) for stance targets, -1 for swing ones (cached per c)."""
        cached = self._cache.get(k.c)
        if cached is None:
            cached = np.array(
                [_stance_scalar(q - math.pi, k) if q > math.pi else -1.0 for q in self.kappa]
            )
            cached.flags.writeable = False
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
    _stacks: dict[float, tuple[FloatArray, BoolArray, FloatArray]] = field(
        default_factory=dict, compare=False, repr=False
    )

    def stacked(self, k: _Consts) -> tuple[FloatArray, BoolArray, FloatArray]:
        """The targets' (K, N) phases, moving legs and stance integrals, as
        :func:`_advance_steps` takes them (cached per ``k.c``, as
        :meth:`_Target.stance_integrals`)."""
        hit = self._stacks.get(k.c)
        if hit is None:
            hit = (
                read_only([t.kappa for t in self.targets]),
                read_only([t.active for t in self.targets], bool),
                read_only([t.stance_integrals(k) for t in self.targets]),
            )
            self._stacks[k.c] = hit
        return hit

    @classmethod
    def of(cls, gait: Gait) -> _GaitTable:
        """Targets (held: row k equals row k-1) and 2pi/period [rad/s].

        Memoised for the last few gaits (a Gait is frozen): building one
        takes ~90 us, and every prediction that plays a transition to its
        end (the body planner's, at each retarget of a transition) would
        build its destination's again."""
        hit = _TABLES.get(id(gait))
        if hit is not None and hit[0] is gait:
            return hit[1]
        rows = gait.keyframes
        targets = tuple(_Target.of(rows[k], rows[k - 1]) for k in range(len(rows)))
        table = cls(gait.times.tolist(), targets, gait.period_s, TWO_PI / gait.period_s)
        if len(_TABLES) >= _TABLES_KEPT:
            _TABLES.pop(next(iter(_TABLES)))  # the oldest
        _TABLES[id(gait)] = (gait, table)  # the gait held: its id stays its own
        return table


#: :meth:`_GaitTable.of`'s memo: id(gait) -> (gait, table), oldest first.
_TABLES: dict[int, tuple[Gait, _GaitTable]] = {}
_TABLES_KEPT = 16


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
    feedforward: float  #: 0 off, 1 forward, 2 signed
    cgs: bool
    min_swing_omega: float
    #: the fields above in this order as float64 (flags 1.0 / 0.0), for the kernel
    vector: FloatArray = field(compare=False, repr=False)

    @classmethod
    def of(cls, p: CpgParams) -> _Consts:
        """Clamp-zone edges a = asin(c), b = pi - a and G(pi) for ``p``."""
        a = math.asin(p.sin_clamp)
        total = 2.0 * (p.sin_clamp * a + math.cos(a))
        values = (
            p.lam, p.gamma, p.sin_clamp, a, math.pi - a, math.cos(a), total,
            p.overshoot_tol, p.omega_max, p.alpha, p.mu,
            _FEEDFORWARD_CODES[p.feedforward],
            p.constant_ground_speed, p.min_swing_omega,
        )  # fmt: skip
        vector = np.array([float(v) for v in values])
        vector.flags.writeable = False
        return cls(*values, vector=vector)  # type: ignore[arg-type]


def _stance_scalar(v: float, k: _Consts) -> float:
    """:func:`gaitstudio.cpg.maths._stance_integral` G(v) of one value v in [0, pi] (hot path)."""
    if v <= k.a:
        return k.c * v
    if v <= k.b:
        return k.c * k.a + k.cos_a - math.cos(v)
    return k.c * (k.a + v - k.b) + 2.0 * k.cos_a


@kernel(F1R, F1R, F1R, B1R, F1R, f8, f8, F1R, f8)
def _advance_kernel(theta, r, kappa, active, kappa_g, time_left, dt, k, nominal_omega):  # type: ignore[no-untyped-def]
    """One update of every leg by ``dt`` [s]: the (4, N) block of new theta, r, x, y.

    Same maths as ``cpg.reference.reference_update`` (tests check
    they agree): omega = feedforward + Kuramoto, clipped; theta += psi dt
    capped at the forward distance; exact amplitude step. ``kappa``,
    ``active``, ``kappa_g``: the target, its moving legs and
    :meth:`_Target.stance_integrals`; ``k``: :attr:`_Consts.vector`
    (``Cpg.update_args`` gathers them all).
    """
    lam, gamma, c, a_edge, b_edge, cos_a, stance_total = k[0], k[1], k[2], k[3], k[4], k[5], k[6]
    tol_edge, omega_max, alpha, mu = TWO_PI - k[7], k[8], k[9], k[10]
    feedforward, signed = k[11] != 0.0, k[11] == 2.0
    cgs, min_swing = k[12] != 0.0, k[13]
    n = theta.shape[0]
    pi = math.pi
    se = np.zeros(n)
    ce = np.zeros(n)
    sum_s = sum_c = 0.0
    if lam > 0.0:
        for i in range(n):
            e = theta[i] - kappa[i]
            se[i], ce[i] = math.sin(e), math.cos(e)
            if active[i]:
                sum_s += se[i]
                sum_c += ce[i]
    inv_p = 1.0 / (time_left if time_left > dt else dt)
    decay = math.exp(-2.0 * alpha * mu * dt)
    r_min2 = _R_MIN * _R_MIN
    ca = c * a_edge
    out = np.empty((4, n))
    for i in range(n):
        th, ri, q, act, g_q = theta[i], r[i], kappa[i], active[i], kappa_g[i]
        s = math.sin(th)
        om = lam * (sum_s * ce[i] - sum_c * se[i]) if s > 0.0 and act else 0.0
        back = 0.0
        if feedforward:
            d = (q - th) % TWO_PI
            if d > tol_edge:
                if not act:
                    back = TWO_PI - d  # a held leg just past its target settles back
                d = 0.0
            elif d > 0.0:
                # the signed rule: a target a little behind pulls back (the
                # clip below then keeps the leg waiting)
                behind = signed and d > TWO_PI - SIGNED_REACH_RAD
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
                    cycle = pi + ri * stance_total / gamma
                    if dw < 0.0:
                        dw += cycle
                    if behind:
                        dw -= cycle
                    om += dw * inv_p
                else:
                    om += (d - TWO_PI if behind else d) * inv_p
                if s > 0.0 and act and om < min_swing and not behind:
                    om = min_swing  # a swing leg with its target ahead keeps moving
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
        out[0, i] = th_new
        out[1, i] = ri
        out[2, i] = ri * math.cos(th_new)
        out[3, i] = ri * math.sin(th_new)
    return out


def clock_plans(
    table: _GaitTable, clock_s: float, dt: float, steps: int
) -> tuple[FloatArray, np.ndarray, FloatArray]:
    """The gait clock over ``steps`` updates of ``dt`` [s] from ``clock_s``
    [s] (no transition), as ``Cpg._advance_clock`` runs it, to the last
    bit: (the (steps + 1,) clocks before each update and after the last,
    the (steps,) int64 target keyframes and times left [s] of each
    update's plan, ``Cpg._plan``'s
    :func:`~gaitstudio.cpg.maths.target_in_times`)."""
    period = table.period_s
    clocks = np.empty(steps + 1)
    for j in range(steps + 1):
        clocks[j] = clock_s
        clock_s = (clock_s + dt) % period
    keyframes, time_left = _targets_in_times(
        np.asarray(table.times), period, clocks[:steps] / period
    )
    return clocks, keyframes.astype(np.int64), time_left


def run_gait(
    theta: FloatArray,
    r: FloatArray,
    clock_s: float,
    dt: float,
    steps: int,
    table: _GaitTable,
    k: _Consts,
) -> tuple[FloatArray, float]:
    """``steps`` updates of every leg by ``dt`` [s] on the gait of ``table``
    (no transition, the clock running from ``clock_s`` [s]): what ``steps``
    calls of ``Cpg.step(dt)`` compute, without their bookkeeping (one
    :func:`_advance_kernel` call per step).

    Returns ((steps, 4, N) blocks theta, r, x, y after each update, the
    clock after the last [s]). Each update's plan (target keyframe, time
    left) is that of ``Cpg._plan``: :func:`~gaitstudio.cpg.maths.target_in_times`
    of the clock; the steps are one :func:`_advance_steps` call.
    """
    clocks, keyframes, time_left = clock_plans(table, clock_s, dt, steps)
    kappas, actives, integrals = table.stacked(k)
    out = _advance_steps(theta, r, kappas, actives, integrals, keyframes, time_left,
                         np.full(steps, dt), k.vector, table.nominal_omega)  # fmt: skip
    return out, float(clocks[steps])


@kernel(F1R, F1R, F2R, B2R, F2R, I1R, F1R, F1R, F1R, f8)
def _advance_steps(theta, r, kappas, actives, integrals, keyframes, time_left, dts, k, omega):  # type: ignore[no-untyped-def]
    """``len(dts)`` updates of every leg, the j-th by ``dts[j]`` [s] toward
    target ``keyframes[j]`` (a row of ``kappas``, ``actives``,
    ``integrals``: :meth:`_GaitTable.stacked`) with ``time_left[j]`` [s]
    left: the (steps, 4, N) blocks after each, each :func:`_advance_kernel`
    (one compiled call instead of one per step: ~5 times faster for 10
    steps; it compiles in ~5 s, once, into numba's cache)."""
    steps = dts.shape[0]
    out = np.empty((steps, 4, theta.shape[0]))
    th = theta
    rr = r
    for j in range(steps):
        q = keyframes[j]
        out[j] = _advance_kernel(
            th, rr, kappas[q], actives[q], integrals[q], time_left[j], dts[j], k, omega
        )
        th = out[j, 0]
        rr = out[j, 1]
    return out
