"""One exception tree: every exception class the package defines derives
from :class:`gaitstudio.errors.GaitstudioError`, the public ones live in
``gaitstudio.errors`` and are exported by ``gaitstudio`` itself."""

from __future__ import annotations

import ast
import builtins
import importlib
import inspect
import pkgutil
from pathlib import Path

import pytest

import gaitstudio
from gaitstudio import errors
from gaitstudio.errors import GaitstudioError

PACKAGE = Path(gaitstudio.__file__).resolve().parent
#: modules not imported by the walk (importing ``__main__`` runs the CLI)
SKIP = {"gaitstudio.__main__"}
#: built-in exceptions (Exception, ValueError, ...) by name
BUILTIN_EXCEPTIONS = {
    name
    for name, value in vars(builtins).items()
    if isinstance(value, type) and issubclass(value, BaseException)
}


def _module_names() -> list[str]:
    walk = pkgutil.walk_packages(gaitstudio.__path__, prefix="gaitstudio.")
    return sorted({"gaitstudio", *(m.name for m in walk)} - SKIP)


def _defined_exceptions() -> dict[str, type[BaseException]]:
    """Every exception class defined in a module of the package (at module
    level or nested in a class), by ``module.qualname``."""
    found: dict[str, type[BaseException]] = {}

    def visit(owner: object, module: str) -> None:
        for value in list(vars(owner).values()):
            if not isinstance(value, type) or value.__module__ != module:
                continue
            if issubclass(value, BaseException):
                found[f"{module}.{value.__qualname__}"] = value
            visit(value, module)

    for name in _module_names():
        visit(importlib.import_module(name), name)
    return found


def _classes_with_builtin_exception_bases() -> set[str]:
    """``module.qualname`` of every class statement in the package's source
    that names a built-in exception among its bases (wherever it is: a
    class defined in a function counts too, as ``module.<locals>.Name``)."""
    out: set[str] = set()

    def qualnames(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef):
                bases = {b.id for b in child.bases if isinstance(b, ast.Name)}
                if bases & BUILTIN_EXCEPTIONS:
                    out.add(f"{prefix}{child.name}")
                qualnames(child, f"{prefix}{child.name}.")
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                qualnames(child, f"{prefix}{child.name}.<locals>.")
            else:
                qualnames(child, prefix)

    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        qualnames(ast.parse(path.read_text(encoding="utf-8")), f"{module}.")
    return out


DEFINED = _defined_exceptions()


def test_the_walk_finds_the_package_exceptions() -> None:
    """(The walk itself works: it sees public and private classes.)"""
    assert "gaitstudio.errors.PhysicsError" in DEFINED
    assert "gaitstudio.robot.urdf_check._Refused" in DEFINED
    assert "gaitstudio.yaml_safe._LimitError" in DEFINED
    assert len(DEFINED) >= 18


@pytest.mark.parametrize("name", sorted(DEFINED))
def test_every_exception_class_is_a_gaitstudio_error(name: str) -> None:
    assert issubclass(DEFINED[name], GaitstudioError), (
        f"{name} must derive from gaitstudio.errors.GaitstudioError (keep a built-in "
        "such as ValueError as a second base if callers catch that)"
    )


def test_no_exception_class_hides_from_the_walk() -> None:
    """A class statement with a built-in exception base that the walk did
    not see (defined in a function, say) fails here: define it at module
    level, in gaitstudio/errors.py when it is public."""
    assert _classes_with_builtin_exception_bases() - set(DEFINED) == set()


def test_public_exceptions_live_in_errors_and_are_exported() -> None:
    public = {cls for name, cls in DEFINED.items() if not name.rsplit(".", 1)[1].startswith("_")}
    assert {cls.__module__ for cls in public} == {"gaitstudio.errors"}
    for cls in public:
        assert getattr(gaitstudio, cls.__name__) is cls
        assert cls.__name__ in gaitstudio.__all__ and cls.__name__ in errors.__all__


def test_the_modules_that_raise_them_re_export_the_same_classes() -> None:
    from gaitstudio.geometry import stability
    from gaitstudio.robot import leg_kinematics
    from gaitstudio.sim import physics, sim_loop
    from gaitstudio.studio import editor, preview
    from gaitstudio.web_panels import preview_compute

    assert physics.PhysicsError is errors.PhysicsError
    assert sim_loop.SimLoopError is errors.SimLoopError
    assert stability.StabilityInputError is errors.StabilityInputError
    assert leg_kinematics.NonFiniteError is errors.NonFiniteError
    assert preview.PreviewError is errors.PreviewError
    assert editor.EditorError is errors.EditorError
    assert preview_compute.PreviewsClosed is errors.PreviewsClosed


@pytest.mark.parametrize(
    ("cls", "builtin"),
    [
        (errors.NonFiniteError, ValueError),
        (errors.PhysicsError, ValueError),
        (errors.SimLoopError, ValueError),
        (errors.StabilityInputError, ValueError),
        (errors.PreviewsClosed, RuntimeError),
    ],
)
def test_callers_catching_the_builtin_still_catch_them(
    cls: type[Exception], builtin: type[Exception]
) -> None:
    assert issubclass(cls, builtin)
    assert inspect.getmro(cls)[1] is GaitstudioError
