"""What the command-line modules share: exit codes and error lines.

``gaitstudio.cli`` and ``gaitstudio.cli_certify`` both use these; kept
apart so neither imports the other back.
"""

from __future__ import annotations

import sys

EXIT_OK = 0
"""Every input was fine."""
EXIT_INVALID = 1
"""At least one input was refused (one message per input on stderr)."""
EXIT_USAGE = 2
"""Bad command line (argparse's own code)."""


def error_line(message: str) -> None:
    """Print one error line on stderr."""
    print(message, file=sys.stderr)


def robot_leg_names(robot: str) -> tuple[str, ...]:
    """Leg names of a robot (name in ``robots/``, folder or robot.yaml), read
    from its ``robot.yaml`` and URDF without building the Pinocchio model.

    Raises:
        GaitstudioError: the robot cannot be loaded.
    """
    from gaitstudio.robot.spec import load_robot_spec  # lazy: only `validate` needs it

    spec = load_robot_spec(robot)
    return tuple(str(leg.name) for leg in spec.legs)
