"""Where gaitstudio's own files are: the built-in gaits and robots, and the user's folder.

- Built in: the top-level ``gaits/`` and ``robots/`` of the repository are the
  one copy. A wheel ships them as package data, ``gaitstudio/data/gaits`` and
  ``gaitstudio/data/robots`` (``pyproject.toml``: ``package-dir``); a checkout
  (a ``pip install -e .`` or ``PYTHONPATH``) has them next to the package.
  :func:`builtin_dir` finds them in that order with :mod:`importlib.resources`.
- The user's: gaits saved in the app go to a per-user folder, never into the
  installed package: ``$XDG_DATA_HOME/gaitstudio`` (default
  ``~/.local/share/gaitstudio``), :func:`user_data_dir`.

Nothing here creates a folder: one that does not exist yet is made by
whoever first writes into it (the Files panel's Save).
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path
from typing import Literal

from gaitstudio.errors import InstallError

BuiltinKind = Literal["gaits", "robots"]
"""The folders gaitstudio ships."""
XDG_DATA_HOME = "XDG_DATA_HOME"
"""The XDG base-directory variable of the user's data folders."""
_CHECKOUT_MARK = "pyproject.toml"
"""A file beside ``gaits/`` and ``robots/`` in a checkout of the repository."""


def package_root() -> Path:
    """The folder of the imported ``gaitstudio`` package, as a file-system path.

    Raises:
        InstallError: the package is not on the file system (e.g. imported
            from a zip file): its robots' URDFs must be files for Pinocchio
            and MuJoCo.
    """
    root = resources.files("gaitstudio")
    if not isinstance(root, Path):
        raise InstallError(
            f"gaitstudio is imported from {root}, not from a folder; install it "
            "with pip (its robot files must be on the file system)"
        )
    return root


def builtin_dir(kind: BuiltinKind) -> Path:
    """The built-in ``gaits`` or ``robots`` folder: the wheel's package data
    (``gaitstudio/data/<kind>``), else a checkout's top-level ``<kind>/``.

    Raises:
        InstallError: neither exists (a broken install), naming both places.
    """
    root = package_root()
    shipped = root / "data" / kind
    if shipped.is_dir():
        return shipped
    checkout = root.parent / kind
    if checkout.is_dir() and (root.parent / _CHECKOUT_MARK).is_file():
        return checkout
    raise InstallError(
        f"gaitstudio's built-in {kind} are missing: neither {shipped} (an installed "
        f"wheel) nor {checkout} (a checkout) exists; reinstall gaitstudio"
    )


def user_data_dir() -> Path:
    """The user's gaitstudio folder: ``$XDG_DATA_HOME/gaitstudio``, or
    ``~/.local/share/gaitstudio`` when that variable is unset, empty or not
    an absolute path (the XDG base-directory rule)."""
    base = os.environ.get(XDG_DATA_HOME, "")
    if not os.path.isabs(base):
        return Path.home() / ".local" / "share" / "gaitstudio"
    return Path(base) / "gaitstudio"


__all__ = ["XDG_DATA_HOME", "BuiltinKind", "builtin_dir", "package_root", "user_data_dir"]
