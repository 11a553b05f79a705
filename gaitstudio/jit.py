"""Compiled hot paths: numba's ``njit`` with the project's settings.

The control tick runs a handful of small numeric loops (IK, leg COMs, the
CPG update, the support polygon) a thousand times per simulated second.
Written as plain loops over float64 arrays and compiled by numba, each is
one call of a few microseconds instead of tens of microseconds of
interpreted Python (``benchmarks/bench_robot.py``, ``bench_cpg.py``; the
whole tick in ``bench_physics.py``).

- One source: a kernel is ordinary Python; ``kernel.py_func`` is the same
  code uncompiled, which the tests compare against, and
  ``NUMBA_DISABLE_JIT=1`` runs everything uncompiled for debugging.
- Typed: every kernel declares its argument types (the aliases below), so it
  is compiled once, when its module is imported, never in the middle of a
  run, and a call with other types fails at once (``TypeError``). Arrays
  are float64 / bool / int64 of any layout; read-only ones (the ``*R``
  aliases) also accept writable arrays.
- ``cache=True``: the machine code is cached beside the module
  (``__pycache__``, or numba's user cache ``~/.cache/numba`` when that is
  not writable, e.g. a read-only site-packages; ``$NUMBA_CACHE_DIR`` first
  when set; with none writable, every start compiles, with a warning). The
  first import after an install compiles every kernel (~30 s on a slow
  2-core VM, about a second per kernel); later imports load them in a few
  seconds at most.
- ``nogil=True``: a kernel releases the GIL, so the web app's render thread
  can run while the simulation thread computes.
- numba checks a cached kernel against its own source file only, but a
  kernel that calls a kernel of another module carries a copy of its code,
  and module constants are frozen in. So this module drops every cached
  kernel of the package whenever the kernels' modules, or any package
  module they import, change (:func:`purge_stale_cache`, at import, before
  any kernel is defined).
"""

from __future__ import annotations

import hashlib
import os
import re
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar, cast

import numba
from numba import types

F = TypeVar("F", bound=Callable[..., Any])

f8 = types.float64
"""A float [any unit] (Python floats and ints convert)."""
i8 = types.int64
"""An integer (index or count)."""
b1 = types.boolean
"""A flag (Python bools)."""
F1R = types.Array(types.float64, 1, "A", readonly=True)
"""(N,) float64 array, read by the kernel."""
F2R = types.Array(types.float64, 2, "A", readonly=True)
"""(N, M) float64 array, read by the kernel."""
B1R = types.Array(types.boolean, 1, "A", readonly=True)
"""(N,) bool array, read by the kernel."""
B2R = types.Array(types.boolean, 2, "A", readonly=True)
"""(N, M) bool array, read by the kernel."""
I1R = types.Array(types.int64, 1, "A", readonly=True)
"""(N,) int64 array, read by the kernel."""
I1W = types.Array(types.int64, 1, "A")
"""(N,) int64 array the kernel writes into."""
F1W = types.Array(types.float64, 1, "A")
"""(N,) float64 array the kernel writes into."""
F2W = types.Array(types.float64, 2, "A")
"""(N, M) float64 array the kernel writes into."""
B1W = types.Array(types.boolean, 1, "A")
"""(N,) bool array the kernel writes into."""
B2W = types.Array(types.boolean, 2, "A")
"""(N, M) bool array the kernel writes into."""


_PACKAGE = Path(__file__).resolve().parent
_IMPORT = re.compile(
    r"^[ \t]*from[ \t]+(gaitstudio(?:\.[\w.]+)?|\.+[\w.]*)[ \t]+import[ \t]+"
    r"(?:\(([^)]*)\)|([^\n]*))",
    re.M,
)
STAMP_NAME = "gaitstudio-kernels.sha256"
"""The file in the cache directory that holds the digest of the kernels' sources."""


def _modules(package: Path) -> dict[str, Path]:
    """Every module of the package, subpackages included, by its dotted name
    below the package (``"jit"``, ``"control.tick"``; a subpackage's
    ``__init__.py`` under the subpackage's own name)."""
    modules = {}
    for path in sorted(package.rglob("*.py")):
        parts = path.relative_to(package).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if parts and all(p.isidentifier() for p in parts):
            modules[".".join(parts)] = path
    return modules


def _imported(name: str, is_package: bool, source: str, names: str) -> list[str]:
    """The dotted names (below the package) that ``from SOURCE import NAMES``
    in module ``name`` may load: SOURCE itself, and SOURCE.X for each X of
    NAMES (a submodule, if it is one). Relative imports are resolved."""
    if source.startswith("."):
        dots = len(source) - len(source.lstrip("."))
        base = name.split(".") if name else []
        base = base if is_package else base[:-1]  # a module's package
        base = base[: len(base) - (dots - 1)] if dots > 1 else base
        rest = source[dots:]
        parent = ".".join([*base, *([rest] if rest else [])])
    else:
        parent = source.removeprefix("gaitstudio").lstrip(".")
    listed = [n.split(" as ")[0].strip() for n in names.split("#")[0].split(",")]
    found = [parent] if parent else []
    return found + [f"{parent}.{n}" if parent else n for n in listed if n]


def kernel_sources(package: Path = _PACKAGE) -> list[Path]:
    """The package modules (in any subpackage) that define kernels, and every
    package module they import (transitively, absolute or relative imports):
    the sources compiled code can depend on."""
    modules = _modules(package)
    texts = {name: path.read_text(encoding="utf-8") for name, path in modules.items()}
    todo = ["jit", *(name for name, text in texts.items() if "\n@kernel(" in text)]
    seen: set[str] = set()
    while todo:
        name = todo.pop()
        if name in seen or name not in texts:
            continue
        seen.add(name)
        is_package = modules[name].name == "__init__.py"
        for source, listed, inline in _IMPORT.findall(texts[name]):
            todo.extend(_imported(name, is_package, source, listed or inline))
    return sorted(modules[name] for name in seen)


def cache_dirs(sources: list[Path]) -> list[Path]:
    """The ``__pycache__`` folders beside ``sources``, where numba caches
    their kernels (one per package folder)."""
    return sorted({path.parent / "__pycache__" for path in sources})


def purge_stale_cache(sources: list[Path], cache_dir: Path, others: Sequence[Path] = ()) -> bool:
    """Delete numba's cached kernels in ``cache_dir`` (and in ``others``, the
    cache folders of subpackages) unless ``sources`` (and numba's version)
    are those they were compiled from; True if it deleted. The digest is
    stamped in ``cache_dir``. Quietly does nothing where a directory cannot
    be written."""
    digest = hashlib.sha256(numba.__version__.encode())
    root = Path(os.path.commonpath([p.parent for p in sources])) if sources else Path()
    for path in sources:  # the path below the package: a move between subpackages counts
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    stamp = cache_dir / STAMP_NAME
    try:
        if stamp.read_text() == digest.hexdigest():
            return False
    except OSError:
        pass
    try:
        for folder in [cache_dir, *(d for d in others if d != cache_dir)]:
            for cached in [*folder.glob("*.nbi"), *folder.glob("*.nbc")]:
                cached.unlink(missing_ok=True)
        cache_dir.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:
        return False
    return True


_SOURCES = kernel_sources()
purge_stale_cache(_SOURCES, _PACKAGE / "__pycache__", cache_dirs(_SOURCES))


def python_of(compiled: F) -> F:
    """The uncompiled Python of a kernel (the kernel itself when numba's
    ``NUMBA_DISABLE_JIT=1`` left it uncompiled): for tests and debugging."""
    return cast(F, getattr(compiled, "py_func", compiled))


NO_CACHE_WARNING = (
    "gaitstudio: numba has nowhere to cache the compiled kernels (the package "
    "folder and ~/.cache are not writable); they are compiled at every start. "
    "Set NUMBA_CACHE_DIR to a writable folder to cache them."
)
"""Said once when numba cannot cache (e.g. a read-only install, no writable home)."""
_uncached: list[str] = []


def kernel(*arg_types: Any) -> Callable[[F], F]:
    """Compile ``fn`` now for ``arg_types`` (nopython, cached, GIL released).

    Where numba finds no writable cache folder (``__pycache__`` beside the
    module, ``$NUMBA_CACHE_DIR`` or its user cache: e.g. a read-only
    site-packages and no writable home) it refuses ``cache=True``; the
    kernel is then compiled without a cache, with a warning once."""

    def compile_(fn: F) -> F:
        try:
            return cast(F, numba.njit(tuple(arg_types), cache=True, nogil=True)(fn))
        except RuntimeError as exc:
            if "no locator available" not in str(exc):
                raise
        if not _uncached:
            warnings.warn(NO_CACHE_WARNING, RuntimeWarning, stacklevel=2)
        _uncached.append(fn.__qualname__)
        return cast(F, numba.njit(tuple(arg_types), nogil=True)(fn))

    return compile_


__all__ = [
    "B1R",
    "B1W",
    "B2W",
    "F1R",
    "F1W",
    "F2R",
    "F2W",
    "I1R",
    "NO_CACHE_WARNING",
    "STAMP_NAME",
    "b1",
    "cache_dirs",
    "f8",
    "i8",
    "kernel",
    "kernel_sources",
    "purge_stale_cache",
    "python_of",
]
