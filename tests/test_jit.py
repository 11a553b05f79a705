"""Tests of gaitstudio.jit: which sources the kernels depend on, and the
purge of numba's cache when any of them changes."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import pytest

from gaitstudio import jit


def test_kernel_sources_are_the_kernel_modules_and_their_imports() -> None:
    names = {p.name for p in jit.kernel_sources()}
    # modules that define kernels
    assert {"leg_kernels.py", "cpg_scalar.py", "stability.py", "stance.py"} <= names
    assert {"physics_kernels.py", "jit.py"} <= names
    # what they import: constants and kernels of other modules get compiled in
    assert {"cpg_maths.py", "convex.py", "leg_kinematics.py"} <= names
    # not the code that only calls kernels
    assert not {"controller.py", "physics.py", "app.py", "runner.py"} & names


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
