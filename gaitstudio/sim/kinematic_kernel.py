"""The kinematic backend's tick, compiled (:class:`gaitstudio.sim.backend.KinematicBackend`).

One call poses the feet by forward kinematics, finds the contacts and moves
the base so the feet grounded before and after stay put: the same
arithmetic, in the same order, as the backend's numpy path (which robots
without planar legs keep), so both give the same bits. Predictions, the
switch strip and ``certify`` run this once a tick; in numpy it cost about
as much as the controller's compiled tick itself.
"""

from __future__ import annotations

import numpy as np

from gaitstudio.jit import B1R, F1W, F2R, f8, kernel
from gaitstudio.robot import leg_kernels


@kernel(F2R, F2R, F2R, B1R, F1W, f8, f8)
def kinematic_advance(table, q, feet_before, contacts_before, base, height, tol):  # type: ignore[no-untyped-def]
    """(feet (N, 3) [m], contacts (N,), ok) of joint angles ``q`` (N, 3)
    [rad] (``table``: the feet constants of
    :func:`gaitstudio.robot.leg_kernels.feet`); ``base`` (3,) [m] moves in
    place by minus the mean planar displacement of the feet in contact
    both in ``contacts_before`` at ``feet_before`` and now. A foot touches
    at most ``tol`` [m] above the ground, ``height`` [m] below the body.
    Not ok (nothing moved) for a non-finite angle."""
    feet, ok = leg_kernels.feet(table, q)
    n = feet.shape[0]
    contacts = np.empty(n, np.bool_)
    if not ok:
        return feet, contacts, False
    ground = -height + tol
    count = 0
    sx, sy = 0.0, 0.0
    for i in range(n):
        contacts[i] = feet[i, 2] <= ground
        if contacts[i] and contacts_before[i]:
            sx += feet[i, 0] - feet_before[i, 0]
            sy += feet[i, 1] - feet_before[i, 1]
            count += 1
    if count:
        base[0] -= sx / count
        base[1] -= sy / count
    return feet, contacts, True


__all__ = ["kinematic_advance"]
