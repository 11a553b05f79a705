"""Tests of gaitstudio.jit: which sources the kernels depend on, and the
purge of numba's cache when any of them changes."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import pytest

from gaitstudio import jit


def test_kernel_sources_are_the_kernel_modules_and_their_imports() -> None:
    root = jit._PACKAGE
    names = {p.relative_to(root).as_posix() for p in jit.kernel_sources()}
    # modules that define kernels
    kernels = {"robot/leg_kernels.py", "cpg/scalar.py", "geometry/stability.py"}
    assert kernels | {"control/stance.py", "sim/physics_kernels.py", "jit.py"} <= names
    # what they import: constants and kernels of other modules get compiled in
    assert {"cpg/maths.py", "geometry/convex.py", "robot/leg_kinematics.py"} <= names
    # not the code that only calls kernels
    callers = {"control/controller.py", "sim/physics.py", "app.py", "sim/runner.py"}
    assert not callers & names


def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    pkg = tmp_path / "gaitstudio"
    for rel, text in files.items():
        (pkg / rel).parent.mkdir(parents=True, exist_ok=True)
        (pkg / rel).write_text(text)
    return pkg


def test_kernel_sources_follow_imports_into_subpackages(tmp_path: Path) -> None:
    """After a move into subpackages a kernel's dependencies are still found:
    modules at any depth, absolute and relative imports, a subpackage's
    ``__init__`` imported from; a module (or ``__init__``) no kernel imports
    from is left out."""
    pkg = _package(tmp_path, {
        "__init__.py": "",
        "jit.py": "import numba\n",
        "control/__init__.py": "from gaitstudio.control.limits import CAP\n",
        "control/tick.py": (
            "from gaitstudio.jit import kernel\n"
            "from gaitstudio.cpg import maths\n"
            "from .limits import CAP\n"
            "from ..geometry.convex import (\n    hull,  # a kernel\n    area,\n)\n"
            "\n@kernel()\ndef tick():\n    pass\n"
        ),
        "control/limits.py": "CAP = 3\n",
        "cpg/__init__.py": "",
        "cpg/maths.py": "from . import consts\n",
        "cpg/consts.py": "K = 2.0\n",
        "geometry/__init__.py": "from gaitstudio import control\n",
        "geometry/convex.py": "import numpy as np\n",
        "sim/loop.py": "from gaitstudio.control import tick\n",  # calls kernels only
    })  # fmt: skip
    names = {p.relative_to(pkg).as_posix() for p in jit.kernel_sources(pkg)}
    assert names == {
        "jit.py", "control/tick.py", "control/limits.py", "cpg/__init__.py", "cpg/maths.py",
        "cpg/consts.py", "geometry/convex.py",
    }  # fmt: skip


def test_purge_reaches_the_cache_of_every_kernel_folder(tmp_path: Path) -> None:
    pkg = _package(tmp_path, {"jit.py": "", "sub/k.py": "@kernel(\n"})
    sources = [pkg / "jit.py", pkg / "sub" / "k.py"]
    dirs = jit.cache_dirs(sources)
    assert dirs == [pkg / "__pycache__", pkg / "sub" / "__pycache__"]
    for d in dirs:
        d.mkdir()
        (d / "k.t-1.py311.nbi").write_text("cached")
    assert jit.purge_stale_cache(sources, dirs[0], dirs)
    assert not [p for d in dirs for p in d.glob("*.nbi")]
    assert (dirs[0] / jit.STAMP_NAME).exists()


def _tree(tmp_path: Path) -> tuple[list[Path], Path]:
    src = tmp_path / "pkg"
    src.mkdir()
    sources = []
    for name, text in (("a.py", "x = 1\n"), ("b.py", "y = 2\n")):
        (src / name).write_text(text)
        sources.append(src / name)
    cache = src / "__pycache__"
    cache.mkdir()
    for name in ("a.k-1.py311.nbi", "a.k-1.py311.1.nbc", "a.cpython-311.pyc"):
        (cache / name).write_text("cached")
    return sources, cache


def test_purge_drops_cached_kernels_until_the_sources_change(tmp_path: Path) -> None:
    sources, cache = _tree(tmp_path)
    assert jit.purge_stale_cache(sources, cache)  # no stamp yet: purged
    assert sorted(p.name for p in cache.iterdir()) == ["a.cpython-311.pyc", jit.STAMP_NAME]
    (cache / "a.k-1.py311.nbi").write_text("compiled again")
    assert not jit.purge_stale_cache(sources, cache)  # same sources: kept
    assert (cache / "a.k-1.py311.nbi").exists()
    sources[1].write_text("y = 3\n")  # a constant another kernel compiled in
    assert jit.purge_stale_cache(sources, cache)
    assert not (cache / "a.k-1.py311.nbi").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write a read-only directory")
def test_purge_is_quiet_where_it_cannot_write(tmp_path: Path) -> None:
    sources, cache = _tree(tmp_path)
    cache.chmod(0o555)
    try:
        assert not jit.purge_stale_cache(sources, cache)
    finally:
        cache.chmod(0o755)


def test_the_package_cache_is_stamped_with_its_sources() -> None:
    stamp = Path(jit.__file__).parent / "__pycache__" / jit.STAMP_NAME
    if not os.access(stamp.parent, os.W_OK):
        pytest.skip("installed read-only: numba uses its user cache")
    assert not jit.purge_stale_cache(jit.kernel_sources(), stamp.parent)


def test_a_kernel_numba_cannot_cache_is_compiled_uncached(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A read-only install with no writable home: numba refuses cache=True
    ("no locator available"); the kernel still compiles, with one warning."""
    real_njit = jit.numba.njit
    calls: list[bool] = []

    def njit(*args: object, cache: bool = False, **kwargs: object) -> object:
        calls.append(cache)
        if cache:
            raise RuntimeError("cannot cache function 'f': no locator available for file 'x.py'")
        return real_njit(*args, **kwargs)

    monkeypatch.setattr(jit.numba, "njit", njit)
    monkeypatch.setattr(jit, "_uncached", [])

    def twice(x: float) -> float:
        return 2.0 * x

    def thrice(x: float) -> float:
        return 3.0 * x

    with pytest.warns(RuntimeWarning, match="NUMBA_CACHE_DIR"):
        compiled = jit.kernel(jit.f8)(twice)
    assert compiled(1.5) == 3.0 and calls == [True, False]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # said once, not per kernel
        assert jit.kernel(jit.f8)(thrice)(1.5) == 4.5
    assert jit._uncached == [
        "test_a_kernel_numba_cannot_cache_is_compiled_uncached.<locals>.twice",
        "test_a_kernel_numba_cannot_cache_is_compiled_uncached.<locals>.thrice",
    ]


def test_other_numba_errors_are_not_hidden(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(*_args: object, **_kwargs: object) -> object:
        raise RuntimeError("another numba error")

    monkeypatch.setattr(jit.numba, "njit", broken)
    with pytest.raises(RuntimeError, match="another numba error"):
        jit.kernel(jit.f8)(lambda x: x)
