"""The defaults that several front ends share, each written once.

The command line (``run``, ``serve``, ``tables``, ``certify``), the headless
runner (:class:`gaitstudio.sim.run_result.RunConfig`), the web app and the
parameter classes all read their defaults here, so ``gaitstudio run`` with
no flags, a ``RunConfig()``, the app's lambda slider and ``CpgParams()``
cannot drift apart (``tests/test_cli.py`` holds the parsers to them). This
module imports nothing: the command line's parsers read it without loading
numpy or the core.
"""

from __future__ import annotations

DEFAULT_ROBOT = "daisy"
"""Robot of every command and of the app (a name in ``robots/``)."""
DEFAULT_GAIT = "tripod"
"""Gait a run or the app starts with (a library name)."""
DEFAULT_LAMBDA = 2.0
"""Kuramoto gain lambda [rad/s]: ``CpgParams.lam``, ``run --lambda``, the
app's slider; the project's choice (the paper's Table II sweeps 0-25)."""
DEFAULT_DT_S = 0.001
"""Control tick [s] (DESIGN.md: dt = 1 ms): ``run --dt``, ``serve --dt``,
``RunConfig.dt_s``, the sim loop's tick, certify's runs."""
DEFAULT_AT_S = 2.0
"""``run --at``: when a run requests its transition [s]."""
DEFAULT_DURATION_S = 6.0
"""``run --duration``: length of a run [s]."""
DEFAULT_JOBS = 2
"""Worker processes of ``tables`` and ``certify`` (the 2-core machine)."""
DEFAULT_HOST = "127.0.0.1"
"""Address ``serve`` binds to (DESIGN.md: localhost unless told otherwise)."""
DEFAULT_PORT = 8080
"""Port of ``serve`` (the next free one if taken)."""
FEEDFORWARD_CHOICES = ("forward", "signed")
"""``run`` / ``certify --feedforward``: the CPG's feedforward distance rules a
run may take (``CpgParams.feedforward`` also has "off", the ablation)."""
DEFAULT_FEEDFORWARD = "forward"
"""``CpgParams.feedforward``, ``RunConfig.feedforward``, ``--feedforward``."""

__all__ = [
    "DEFAULT_AT_S",
    "DEFAULT_DT_S",
    "DEFAULT_DURATION_S",
    "DEFAULT_FEEDFORWARD",
    "DEFAULT_GAIT",
    "DEFAULT_HOST",
    "DEFAULT_JOBS",
    "DEFAULT_LAMBDA",
    "DEFAULT_PORT",
    "DEFAULT_ROBOT",
    "FEEDFORWARD_CHOICES",
]
