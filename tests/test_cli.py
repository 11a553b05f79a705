"""Tests of the command line: ``gaitstudio validate`` and ``python -m gaitstudio``."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from gaitstudio.cli import _build_parser, main
from gaitstudio.gait.files import builtin_gaits_dir

ROOT = Path(__file__).resolve().parent.parent


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gaitstudio", *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
    )


def test_validate_library_exits_zero() -> None:
    files = sorted(str(p) for p in builtin_gaits_dir().glob("*.yaml"))
    assert len(files) == 6  # the paper's five and pentapod
    result = _run("validate", *files)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    assert result.stdout.count(": ok") == 6


def test_validate_warns_about_a_valid_gait_that_cannot_stand(tmp_path: Path) -> None:
    ripple = tmp_path / "ripple.yaml"
    ripple.write_text(
        "name: ripple6\nperiod: 2.0\nkeyframes:\n"
        "  - [0, pi, 4pi/3, 5pi/3, pi, 4pi/3]\n"
        "  - [pi, 4pi/3, 5pi/3, 0, 4pi/3, 5pi/3]\n"
        "  - [4pi/3, 5pi/3, 0, pi, 5pi/3, 0]\n",
        encoding="utf-8",
    )
    result = _run("validate", str(ripple))
    assert result.returncode == 0 and result.stderr == ""  # still a valid gait
    assert f"{ripple}: ok" in result.stdout
    assert f"{ripple}: warning: from 75% to 92% of the cycle only 2 legs" in result.stdout
    quiet = _run("validate", "-q", str(ripple))
    assert quiet.returncode == 0 and quiet.stdout == ""


def test_validate_bad_files_exit_one_one_message_each(tmp_path: Path) -> None:
    typo = tmp_path / "typo.yaml"
    typo.write_text("name: t\nperoid: 1\nkeyframes: [[0, pi]]\n", encoding="utf-8")
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text("a: &a [1]\n" + "".join(f"b{i}: *a\n" for i in range(100)), encoding="utf-8")
    garbage = tmp_path / "garbage.yaml"
    garbage.write_bytes(b"\x00\xff\xfe binary")
    missing = tmp_path / "missing.yaml"
    good = builtin_gaits_dir() / "tripod.yaml"
    result = _run("validate", str(typo), str(good), str(bomb), str(garbage), str(missing))
    assert result.returncode == 1
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 4
    assert lines[0].startswith(f"{typo}, line 2: field 'peroid'")
    assert "did you mean 'period'" in lines[0]
    assert lines[1].startswith(str(bomb)) and "aliases" in lines[1]
    assert lines[2].startswith(str(garbage))
    assert lines[3].startswith(str(missing)) and "not found" in lines[3]
    assert f"{good}: ok" in result.stdout


def test_validate_code_in_a_phase_is_not_run(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    bad = tmp_path / "code.yaml"
    bad.write_text(
        f"name: c\nperiod: 1\nkeyframes:\n  - [0, \"__import__('os').system('touch {marker}')\"]\n",
        encoding="utf-8",
    )
    result = _run("validate", str(bad))
    assert result.returncode == 1
    assert "keyframes[0][1]" in result.stderr
    assert not marker.exists()


def test_main_in_process_quiet_and_unexpected_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    good = str(builtin_gaits_dir() / "wave.yaml")
    assert main(["validate", "-q", good]) == 0
    assert capsys.readouterr().out == ""

    def boom(*_args: object, **_kwargs: object) -> None:
        raise RuntimeError("disk on fire")

    monkeypatch.setattr("gaitstudio.gait.files.load_gait", boom)
    assert main(["validate", good]) == 1
    err = capsys.readouterr().err
    assert "disk on fire" in err and good in err


def test_no_subcommand_prints_help_and_fails(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert "validate" in capsys.readouterr().err


def test_parser_lists_validate() -> None:
    parser = _build_parser()
    args = parser.parse_args(["validate", "a.yaml", "b.yaml", "--robot", "daisy"])
    assert args.files == ["a.yaml", "b.yaml"]
    assert args.robot == "daisy"


def _app_kwargs(monkeypatch: pytest.MonkeyPatch, args: argparse.Namespace) -> dict[str, object]:
    """The keyword arguments ``serve`` (parsed ``args``) hands to ``build_app``,
    caught by a stand-in that stops there (the command then exits 1)."""
    import gaitstudio.serve as serve_module
    from gaitstudio.errors import GaitstudioError

    seen: dict[str, object] = {}

    def fake_build_app(*_args: object, **kwargs: object) -> None:
        seen.update(kwargs)
        raise GaitstudioError("stop here")

    monkeypatch.setattr(serve_module, "build_app", fake_build_app)
    assert args.func(args) == 1
    return seen


def test_serve_takes_a_start_mode(monkeypatch: pytest.MonkeyPatch) -> None:
    parser = _build_parser()
    assert parser.parse_args(["serve"]).mode == "physics"
    args = parser.parse_args(["serve", "--mode", "kinematic", "--port", "0"])
    assert args.mode == "kinematic"
    with pytest.raises(SystemExit):  # argparse refuses another mode
        parser.parse_args(["serve", "--mode", "fast"])
    assert _app_kwargs(monkeypatch, args)["mode"] == "kinematic"  # the mode reaches the app


def test_serve_takes_a_control_tick(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    parser = _build_parser()
    assert parser.parse_args(["serve"]).dt == 0.001
    args = parser.parse_args(["serve", "--dt", "0.005", "--port", "0"])
    assert _app_kwargs(monkeypatch, args)["control_dt_s"] == 0.005  # the tick reaches the app
    monkeypatch.undo()
    capsys.readouterr()
    bad = parser.parse_args(["serve", "--dt", "0.0015", "--port", "0"])
    assert bad.func(bad) == 1  # refused before any server starts
    err = capsys.readouterr().err
    assert "dt = 0.0015 s" in err and "whole multiple" in err and "timestep 0.001 s" in err


def _robot_available() -> bool:
    try:
        from gaitstudio.robot.model import load_robot_spec

        load_robot_spec("daisy")
    except Exception:
        return False
    return True


@pytest.mark.skipif(not _robot_available(), reason="gaitstudio.robot.model not usable yet")
def test_validate_against_robot_legs(tmp_path: Path) -> None:
    seven = tmp_path / "seven.yaml"
    seven.write_text(
        "name: s\nperiod: 1\nlegs: [1, 2, 3, 4, 5, 7]\nkeyframes:\n  - [0, pi, pi, 0, 0, pi]\n",
        encoding="utf-8",
    )
    five = tmp_path / "five.yaml"
    five.write_text("name: f\nperiod: 1\nkeyframes:\n  - [0, pi, pi, 0, 0]\n", encoding="utf-8")
    assert _run("validate", str(seven), str(five)).returncode == 0  # fine without a robot
    result = _run("validate", "--robot", "daisy", str(seven), str(five))
    assert result.returncode == 1
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 2
    assert "unknown leg 7" in lines[0] and "line 3" in lines[0]
    assert lines[1].startswith(str(five)) and "5 columns for the robot's 6 legs" in lines[1]
    library = sorted(str(p) for p in builtin_gaits_dir().glob("*.yaml"))
    assert _run("validate", "--robot", "daisy", *library).returncode == 0


def test_validate_unknown_robot_fails_cleanly() -> None:
    result = _run("validate", "--robot", "no_such_robot", str(builtin_gaits_dir() / "tripod.yaml"))
    assert result.returncode == 1
    assert "Traceback" not in result.stderr
    assert "no_such_robot" in result.stderr


def test_run_physics_refuses_a_tick_that_is_not_whole_timesteps(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code = main(["run", "--physics", "--dt", "0.0015", "--duration", "0.1", "--json"])
    assert code == 1
    captured = capsys.readouterr()
    assert "whole multiple" in captured.err and "0.0015" in captured.err
    assert captured.out == ""  # no half-run result printed


_MEASURED = """
import atexit, sys
def peak():  # this process's own peak RSS (VmHWM restarts at exec; ru_maxrss does not)
    with open(sys.argv[1], "w") as out:
        out.write(next(l for l in open("/proc/self/status") if l.startswith("VmHWM")).split()[1])
atexit.register(peak)
from gaitstudio.cli import main
raise SystemExit(main(sys.argv[2:]))
"""


def _run_measured(tmp_path: Path, *args: str) -> tuple[int, str, str, float, float]:
    """(exit code, stdout, stderr, seconds, peak RSS [MB]) of ``gaitstudio ARGS``."""
    import time

    peak = tmp_path / "peak_kb.txt"
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", _MEASURED, str(peak), *args],
        capture_output=True, text=True, cwd=ROOT, timeout=60,
    )  # fmt: skip
    seconds = time.perf_counter() - start
    return done.returncode, done.stdout, done.stderr, seconds, int(peak.read_text()) / 1024


def test_one_exit_code_convention_for_every_command(tmp_path: Path) -> None:
    """0 ok, 1 bad input (one line on stderr, no traceback, refused before
    the heavy imports: under 2 s and 200 MB), 2 bad command line."""
    robot = tmp_path / "robot"
    robot.mkdir()
    daisy = (ROOT / "robots" / "daisy" / "robot.yaml").read_text(encoding="utf-8")
    (robot / "robot.yaml").write_text(daisy.replace("daisy.urdf", "../../etc/passwd"))
    tripod = str(builtin_gaits_dir() / "tripod.yaml")
    import shutil

    huge = tmp_path / "huge"  # a 200 MB URDF (sparse: nothing written)
    shutil.copytree(ROOT / "robots" / "daisy", huge)
    with open(huge / "daisy.urdf", "r+b") as handle:
        handle.truncate(200_000_000)
    digits = tmp_path / "digits.yaml"
    digits.write_text(f"name: d\nperiod: 1\nkeyframes:\n  - [{'7' * 5000}, 0, 0, 0, 0, 0]\n")
    bad_input = [
        ("serve", "--robot", str(robot), "--port", "0"),
        ("serve", "--gait", "no_such_gait", "--port", "0"),
        ("serve", "--robot", str(huge), "--port", "0"),
        ("run", "--robot", str(robot), "--duration", "0.01"),
        ("run", "--gait", str(digits), "--duration", "0.01"),
        ("run", "--to", str(digits), "--duration", "0.01"),
        ("run", "--seed", "1", "--duration", "0.01"),  # a seed needs --physics
        ("validate", "--robot", str(robot), tripod),
        ("validate", str(digits)),
    ]
    for args in bad_input:
        code, out, err, seconds, rss_mb = _run_measured(tmp_path, *args)
        assert (code, out) == (1, ""), args
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in err, (args, err)
        if str(robot) in args:
            assert str(robot / "robot.yaml") in lines[0] and "'urdf'" in lines[0], lines
        if str(huge) in args:
            assert lines[0].endswith("daisy.urdf: a URDF of at most 4000000 bytes, found 200000000")
        if str(digits) in args:
            assert lines[0].startswith(f"{digits}, line 4: field 'keyframes[0][0]'"), lines
        assert seconds < 2.0 and rss_mb < 200, (args, seconds, rss_mb)
    for args in [("serve", "--port", "eighty"), ("run", "--bogus"), ("validate",), ("nope",)]:
        result = _run(*args)
        assert result.returncode == 2 and "usage:" in result.stderr, args


def test_serve_allow_origin_is_repeatable_and_checked(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    parser = _build_parser()
    assert parser.parse_args(["serve"]).allow_origin == []
    args = parser.parse_args(
        ["serve", "--allow-origin", "https://studio.example.org", "--allow-origin", "http://h:81"]
    )
    origins = _app_kwargs(monkeypatch, args)["allow_origins"]
    assert origins == ("https://studio.example.org", "http://h:81")
    with pytest.raises(SystemExit) as info:
        parser.parse_args(["serve", "--allow-origin", "studio.example.org"])  # no scheme
    assert info.value.code == 2 and "an origin such as" in capsys.readouterr().err
    assert "no Origin header" in parser._subparsers._group_actions[0].choices["serve"].description  # type: ignore[union-attr]


def test_a_broken_install_is_one_message_not_a_traceback(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A wheel without its package data (the bug this layout fixes: 'known
    robots: none') says what is missing and where it looked."""
    from gaitstudio import package_data

    root = tmp_path / "site-packages" / "gaitstudio"
    root.mkdir(parents=True)
    monkeypatch.setattr(package_data, "package_root", lambda: root)
    assert main(["run", "--gait", "tripod", "--duration", "0.01"]) == 1
    err = capsys.readouterr().err
    assert "built-in" in err and "are missing" in err and str(root / "data") in err
    assert "Traceback" not in err


def test_the_command_line_defaults_are_the_parameters_defaults() -> None:
    """Each default is written once (gaitstudio/defaults.py): ``run`` with no
    flags is a ``RunConfig()``, whose lambda is ``CpgParams()``'s; ``serve``,
    the app, its lambda slider and the sim loop start from the same ones."""
    import dataclasses
    import inspect

    from gaitstudio.app import App, build_app
    from gaitstudio.control.controller import ControllerParams
    from gaitstudio.cpg.generator import CpgParams
    from gaitstudio.serve import serve
    from gaitstudio.sim.run_result import RunConfig
    from gaitstudio.sim.sim_loop import SimLoop
    from gaitstudio.web_panels.gait import GaitPanel

    def default(fn: object, name: str) -> object:
        return inspect.signature(fn).parameters[name].default  # type: ignore[arg-type]

    run = _build_parser().parse_args(["run"])
    config = RunConfig()
    flags = {  # RunConfig field -> the flag's dest
        "robot": "robot", "gait": "gait", "to": "to", "at_s": "at",
        "transition_time_s": "transition_time", "duration_s": "duration", "dt_s": "dt",
        "lam": "lam", "physics": "physics", "seed": "seed",
        "stop_after_coupled_s": "stop_after_coupled", "feedforward": "feedforward",
    }  # fmt: skip
    for f in dataclasses.fields(RunConfig):
        if f.name in flags:
            assert getattr(run, flags[f.name]) == getattr(config, f.name), f.name
    assert run.lam == CpgParams().lam == ControllerParams().cpg.lam == 2.0  # DESIGN.md's example
    assert run.dt == 0.001  # DESIGN.md: dt = 1 ms by default
    assert run.feedforward == CpgParams().feedforward == "forward"
    assert default(App.__init__, "lam") == default(GaitPanel.__init__, "lam") == run.lam
    srv = _build_parser().parse_args(["serve"])
    for fn in (serve, build_app):
        assert default(fn, "robot") == srv.robot == run.robot
        assert default(fn, "gait") == srv.gait == run.gait
        assert (default(fn, "host"), default(fn, "port")) == (srv.host, srv.port)
        assert default(fn, "control_dt_s") == srv.dt == run.dt
    assert default(SimLoop.__init__, "control_dt_s") == run.dt
    certify = _build_parser().parse_args(["certify"])
    assert certify.robot == run.robot
    assert certify.jobs == _build_parser().parse_args(["tables"]).jobs
