"""gaitstudio: keyframe-CPG gait design and live, stable gait transitions.

The public names of the core are available from the package itself, e.g.
``from gaitstudio import GaitController, load_gait, Robot``, and every
public exception class (the tree under :class:`GaitstudioError`, all in
:mod:`gaitstudio.errors`). They are
imported on first use (PEP 562), so ``import gaitstudio`` stays cheap:
``gaitstudio validate`` never loads Pinocchio or MuJoCo.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from gaitstudio import errors as _errors

if TYPE_CHECKING:  # real imports for type checkers; at run time see __getattr__
    from gaitstudio.arrangement import SearchResult, search_arrangement
    from gaitstudio.backend import Backend, BackendState, KinematicBackend
    from gaitstudio.body import BodyParams, BodyTarget, predictive_target
    from gaitstudio.certify import CertifyRow
    from gaitstudio.controller import ControllerParams, ControllerSnapshot, GaitController
    from gaitstudio.cpg import Cpg, CpgParams, CpgState, foot_positions
    from gaitstudio.errors import (
        ControllerError,
        EditorError,
        FileFormatError,
        GaitError,
        GaitstudioError,
        InputRefused,
        InstallError,
        NonFiniteError,
        PhysicsError,
        PreviewError,
        PreviewsClosed,
        PreviewTimeout,
        PreviewWorkerDied,
        RobotError,
        SimLoopError,
        StabilityInputError,
        SynthesisError,
    )
    from gaitstudio.gait import (
        Gait,
        builtin_gaits_dir,
        format_phase,
        gait_to_yaml,
        library_dir,
        library_dirs,
        load_gait,
        load_gait_text,
        load_library,
        parse_phase,
        resolve_gait,
        save_gait,
    )
    from gaitstudio.metrics import TransitionStatus
    from gaitstudio.physics import MujocoBackend
    from gaitstudio.robot import Robot, RobotSpec, load_robot_spec
    from gaitstudio.runner import RunConfig, RunLoop, RunResult, run
    from gaitstudio.search_stats import SearchStats
    from gaitstudio.sim_loop import SimLoop
    from gaitstudio.stability import stability_margin, support_polygon
    from gaitstudio.switch_strip import SwitchStrip, predict_strip
    from gaitstudio.synthesis import Synthesis, SynthesisParams, synthesize
    from gaitstudio.transition_preview import TransitionPrediction, predict_transition

#: public name -> module that defines it
_EXPORTS: dict[str, str] = {
    # gaits and files
    "Gait": "gait",
    "parse_phase": "gait",
    "format_phase": "gait",
    "load_gait": "gait",
    "load_gait_text": "gait",
    "save_gait": "gait",
    "gait_to_yaml": "gait",
    "load_library": "gait",
    "resolve_gait": "gait",
    "library_dir": "gait",
    "library_dirs": "gait",
    "builtin_gaits_dir": "gait",
    # the CPG
    "Cpg": "cpg",
    "CpgParams": "cpg",
    "CpgState": "cpg",
    "foot_positions": "cpg",
    # robot, stability, body
    "Robot": "robot",
    "RobotSpec": "robot",
    "load_robot_spec": "robot",
    "support_polygon": "stability",
    "stability_margin": "stability",
    "search_arrangement": "arrangement",
    "SearchResult": "arrangement",
    "SearchStats": "search_stats",
    "BodyParams": "body",
    "BodyTarget": "body",
    "predictive_target": "body",
    # controller and runs
    "GaitController": "controller",
    "ControllerParams": "controller",
    "ControllerSnapshot": "controller",
    "TransitionStatus": "metrics",
    "Backend": "backend",
    "BackendState": "backend",
    "KinematicBackend": "backend",
    "MujocoBackend": "physics",
    "RunConfig": "runner",
    "RunResult": "runner",
    "RunLoop": "runner",
    "run": "runner",
    "CertifyRow": "certify",
    "SimLoop": "sim_loop",
    # transitions predicted before they are made
    "TransitionPrediction": "transition_preview",
    "predict_transition": "transition_preview",
    "SwitchStrip": "switch_strip",
    "predict_strip": "switch_strip",
    # gaits for the legs that still work
    "Synthesis": "synthesis",
    "SynthesisParams": "synthesis",
    "synthesize": "synthesis",
}
# errors: the whole tree, as gaitstudio.errors lists it (that module imports nothing)
_EXPORTS.update(dict.fromkeys((n for n in _errors.__all__ if n != "DOCUMENT_FIELD"), "errors"))

__all__ = [
    "Backend",
    "BackendState",
    "BodyParams",
    "BodyTarget",
    "CertifyRow",
    "ControllerError",
    "ControllerParams",
    "ControllerSnapshot",
    "Cpg",
    "CpgParams",
    "CpgState",
    "EditorError",
    "FileFormatError",
    "Gait",
    "GaitController",
    "GaitError",
    "GaitstudioError",
    "InputRefused",
    "InstallError",
    "KinematicBackend",
    "MujocoBackend",
    "NonFiniteError",
    "PhysicsError",
    "PreviewError",
    "PreviewTimeout",
    "PreviewWorkerDied",
    "PreviewsClosed",
    "Robot",
    "RobotError",
    "RobotSpec",
    "RunConfig",
    "RunLoop",
    "RunResult",
    "SearchResult",
    "SearchStats",
    "SimLoop",
    "SimLoopError",
    "StabilityInputError",
    "SwitchStrip",
    "Synthesis",
    "SynthesisError",
    "SynthesisParams",
    "TransitionPrediction",
    "TransitionStatus",
    "builtin_gaits_dir",
    "foot_positions",
    "format_phase",
    "gait_to_yaml",
    "library_dir",
    "library_dirs",
    "load_gait",
    "load_gait_text",
    "load_library",
    "load_robot_spec",
    "parse_phase",
    "predict_strip",
    "predict_transition",
    "predictive_target",
    "resolve_gait",
    "run",
    "save_gait",
    "search_arrangement",
    "stability_margin",
    "support_polygon",
    "synthesize",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'gaitstudio' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"gaitstudio.{module}"), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
