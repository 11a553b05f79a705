"""The package: its top-level API (every advertised name resolves, lazily)
and its wheel (the built-in gaits and robots ship inside it)."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import gaitstudio
from gaitstudio import jit

ROOT = Path(__file__).resolve().parent.parent
#: What a wheel is not built from: artefacts of earlier builds and installs
#: (a stale ``build/lib`` would slip removed modules into the wheel), caches.
_NOT_SOURCES = shutil.ignore_patterns(
    ".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", ".*_cache", ".hypothesis",
    "test-output",
)  # fmt: skip
#: pip's words when the package index (for the build's setuptools) is unreachable.
_OFFLINE = ("No matching distribution found", "Could not find a version", "NewConnectionError")


@pytest.mark.parametrize("name", gaitstudio.__all__)
def test_every_public_name_resolves(name: str) -> None:
    assert getattr(gaitstudio, name) is not None


def test_unknown_name_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no_such_name"):
        _ = gaitstudio.no_such_name  # type: ignore[attr-defined]


def test_import_is_cheap() -> None:
    code = "import sys, gaitstudio; print('pinocchio' in sys.modules, 'mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_all_lists_exactly_the_lazy_exports() -> None:
    assert sorted(gaitstudio.__all__) == sorted(gaitstudio._EXPORTS)


def test_no_test_helper_ships_in_the_package() -> None:
    """Browser drivers and other test tooling live under tests/ (the wheel
    ships every module of gaitstudio/): no package module drives Playwright
    (tests/web/chromium.py) or uses pytest or hypothesis."""
    import re

    helpers = re.compile(r"\bplaywright\b|^\s*(?:import|from)\s+(?:pytest|hypothesis)\b", re.M)
    shipped = [
        p.relative_to(ROOT).as_posix()
        for p in (ROOT / "gaitstudio").rglob("*.py")
        if helpers.search(p.read_text(encoding="utf-8"))
    ]
    assert shipped == []


def _files_under(folder: Path) -> dict[str, bytes]:
    """Every file below ``folder`` (hidden ones and caches excepted), by relative path."""
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and "__pycache__" not in p.parts and not p.name.startswith(".")
    }


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> zipfile.ZipFile:
    """The wheel ``pip wheel --no-deps`` builds from a clean copy of the sources."""
    work = tmp_path_factory.mktemp("wheel")
    shutil.copytree(ROOT, work / "src", ignore=_NOT_SOURCES)
    built = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(work / "dist"),
         str(work / "src")],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    if built.returncode != 0 and any(word in built.stderr for word in _OFFLINE):
        pytest.skip(f"cannot build a wheel offline (setuptools from the index): {built.stderr}")
    assert built.returncode == 0, built.stderr
    (path,) = (work / "dist").glob("gaitstudio-*.whl")
    return zipfile.ZipFile(path)


@pytest.mark.slow
def test_the_wheel_ships_the_built_in_gaits_and_robots(wheel: zipfile.ZipFile) -> None:
    names = set(wheel.namelist())
    gaits = _files_under(ROOT / "gaits")
    robots = _files_under(ROOT / "robots")
    assert {"tripod.yaml", "wave.yaml"} <= set(gaits) and "daisy/robot.yaml" in robots
    assert "daisy/daisy.urdf" in robots
    for folder, files in (("gaits", gaits), ("robots", robots)):
        for name, content in files.items():
            assert wheel.read(f"gaitstudio/data/{folder}/{name}") == content, name
    shipped = {n for n in names if n.startswith("gaitstudio/data/")}
    expected = {f"gaitstudio/data/gaits/{n}" for n in gaits if n.endswith(".yaml")}
    expected |= {f"gaitstudio/data/robots/{n}" for n in robots}
    assert shipped == expected  # the one copy: nothing else, nothing missing


@pytest.mark.slow
def test_the_wheel_has_every_module_and_nothing_at_the_top_level(
    wheel: zipfile.ZipFile,
) -> None:
    names = set(wheel.namelist())
    modules = {
        p.relative_to(ROOT).as_posix()
        for p in (ROOT / "gaitstudio").rglob("*.py")
        if "__pycache__" not in p.parts
    }
    assert modules - names == set()  # pyproject.toml lists every subpackage
    tops = {n.split("/", 1)[0] for n in names}
    (dist_info,) = tops - {"gaitstudio"}  # no top-level gaits/ or robots/
    assert dist_info.startswith("gaitstudio-") and dist_info.endswith(".dist-info")
    entry_points = wheel.read(f"{dist_info}/entry_points.txt").decode()
    assert "gaitstudio = gaitstudio.cli:main" in entry_points


def _imported(path: Path, modules: dict[str, Path]) -> set[str]:
    """The package's modules a file imports anywhere in it: at the top, in
    functions, under TYPE_CHECKING (the text, as a reader meets it)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name in modules)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module in modules:
            for alias in node.names:
                full = f"{node.module}.{alias.name}"
                found.add(full if full in modules else node.module)
    return found


def test_the_package_has_no_import_cycles() -> None:
    """Issue 23: no module imports, even lazily or for types only, a module
    that imports it back (directly or through others). ``gaitstudio``
    itself (its lazy public names) is left out: nothing inside imports it
    for a name of its own."""
    # every module by its dotted name (jit's own list, which its cache purge uses)
    modules = {
        ".".join(["gaitstudio", *filter(None, [name])]): path
        for name, path in jit._modules(ROOT / "gaitstudio").items()
    }
    graph = {
        name: _imported(path, modules) - {"gaitstudio", name} for name, path in modules.items()
    }
    cycles: list[list[str]] = []
    state: dict[str, int] = {}  # 1: on the path, 2: done
    path: list[str] = []

    def visit(name: str) -> None:
        state[name] = 1
        path.append(name)
        for nxt in sorted(graph[name]):
            if state.get(nxt) == 1:
                cycles.append([*path[path.index(nxt) :], nxt])
            elif nxt not in state:
                visit(nxt)
        path.pop()
        state[name] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name)
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)
