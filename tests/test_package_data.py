"""gaitstudio.package_data: the built-in gaits and robots (wheel or checkout), the user's folder."""

from __future__ import annotations

from pathlib import Path

import pytest

from gaitstudio import package_data
from gaitstudio.errors import GaitstudioError, InstallError
from gaitstudio.package_data import builtin_dir, package_root, user_data_dir

ROOT = Path(__file__).resolve().parent.parent


def test_a_checkout_uses_its_top_level_folders() -> None:
    assert package_root() == ROOT / "gaitstudio"
    assert not (ROOT / "gaitstudio" / "data").exists()  # the one copy is top-level
    assert builtin_dir("gaits") == ROOT / "gaits"
    assert builtin_dir("robots") == ROOT / "robots"


def _fake_site(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A package folder in a fake site-packages (no pyproject.toml beside it)."""
    root = tmp_path / "site-packages" / "gaitstudio"
    root.mkdir(parents=True)
    monkeypatch.setattr(package_data, "package_root", lambda: root)
    return root


def test_an_installed_wheel_uses_its_package_data(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    root = _fake_site(tmp_path, monkeypatch)
    # a stray top-level folder in site-packages (the old lookup) is not used
    (root.parent / "robots" / "daisy").mkdir(parents=True)
    (root / "data" / "gaits").mkdir(parents=True)
    (root / "data" / "robots").mkdir()
    assert builtin_dir("gaits") == root / "data" / "gaits"
    assert builtin_dir("robots") == root / "data" / "robots"


def test_the_package_data_comes_before_a_checkout(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    root = _fake_site(tmp_path, monkeypatch)
    (root.parent / "pyproject.toml").write_text("")
    (root.parent / "gaits").mkdir()
    assert builtin_dir("gaits") == root.parent / "gaits"
    (root / "data" / "gaits").mkdir(parents=True)
    assert builtin_dir("gaits") == root / "data" / "gaits"


def test_missing_built_in_folders_name_both_places(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    root = _fake_site(tmp_path, monkeypatch)
    (root.parent / "robots").mkdir()  # site-packages/robots: not a checkout
    with pytest.raises(InstallError, match="built-in robots are missing") as missing:
        builtin_dir("robots")
    assert str(root / "data" / "robots") in str(missing.value)
    assert str(root.parent / "robots") in str(missing.value)
    assert isinstance(missing.value, GaitstudioError)  # the CLI prints it, no traceback


def test_a_package_off_the_file_system_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    class Zipped:
        def __str__(self) -> str:
            return "/tmp/gaitstudio.zip/gaitstudio"

    monkeypatch.setattr(package_data.resources, "files", lambda _name: Zipped())
    with pytest.raises(InstallError, match=r"gaitstudio\.zip"):
        package_root()


def test_user_data_dir_follows_xdg(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    assert user_data_dir() == tmp_path / "data" / "gaitstudio"
    default = tmp_path / "home" / ".local" / "share" / "gaitstudio"
    for ignored in ("", "data"):  # empty, or relative: the spec says ignore it
        monkeypatch.setenv("XDG_DATA_HOME", ignored)
        assert user_data_dir() == default
    monkeypatch.delenv("XDG_DATA_HOME")
    assert user_data_dir() == default
    assert not default.exists()  # looking it up creates nothing


def test_the_suite_never_uses_the_real_home(user_data_in_tmp: Path, tmp_path: Path) -> None:
    assert user_data_dir() == user_data_in_tmp / "gaitstudio"
    assert user_data_in_tmp.parent == tmp_path
