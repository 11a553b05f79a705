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
    from gaitstudio.control.arrangement import SearchResult, search_arrangement
    from gaitstudio.control.body import BodyParams, BodyTarget, lookahead_target, predictive_target
    from gaitstudio.control.controller import ControllerParams, ControllerSnapshot, GaitController
    from gaitstudio.control.metrics import TransitionStatus
    from gaitstudio.control.search_stats import SearchStats
    from gaitstudio.cpg.generator import Cpg, CpgParams, CpgState, foot_positions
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
    from gaitstudio.gait.files import (
        builtin_gaits_dir,
        gait_to_yaml,
        library_dir,
        library_dirs,
        load_gait,
        load_gait_text,
        load_library,
        resolve_gait,
        save_gait,
    )
    from gaitstudio.gait.model import Gait, format_phase, parse_phase
    from gaitstudio.geometry.stability import stability_margin, support_polygon
    from gaitstudio.paper.certify import CertifyRow
    from gaitstudio.robot.model import Robot, RobotSpec, load_robot_spec
    from gaitstudio.sim.backend import Backend, BackendState, KinematicBackend
    from gaitstudio.sim.physics import MujocoBackend
    from gaitstudio.sim.runner import RunConfig, RunLoop, RunResult, run
    from gaitstudio.sim.sim_loop import SimLoop
    from gaitstudio.studio.switch_strip import SwitchStrip, predict_strip
    from gaitstudio.studio.synthesis import Synthesis, SynthesisParams, synthesize
    from gaitstudio.studio.transition_preview import TransitionPrediction, predict_transition

#: public name -> module that defines it
_EXPORTS: dict[str, str] = {
    # gaits and files
    "Gait": "gait.model",
    "parse_phase": "gait.model",
    "format_phase": "gait.model",
    "load_gait": "gait.files",
    "load_gait_text": "gait.files",
    "save_gait": "gait.files",
    "gait_to_yaml": "gait.files",
    "load_library": "gait.files",
    "resolve_gait": "gait.files",
    "library_dir": "gait.files",
    "library_dirs": "gait.files",
    "builtin_gaits_dir": "gait.files",
    # the CPG
    "Cpg": "cpg.generator",
    "CpgParams": "cpg.generator",
    "CpgState": "cpg.generator",
    "foot_positions": "cpg.generator",
    # robot, stability, body
    "Robot": "robot.model",
    "RobotSpec": "robot.model",
    "load_robot_spec": "robot.model",
    "support_polygon": "geometry.stability",
    "stability_margin": "geometry.stability",
    "search_arrangement": "control.arrangement",
    "SearchResult": "control.arrangement",
    "SearchStats": "control.search_stats",
    "BodyParams": "control.body",
    "BodyTarget": "control.body",
    "lookahead_target": "control.body",
    "predictive_target": "control.body",
    # controller and runs
    "GaitController": "control.controller",
    "ControllerParams": "control.controller",
    "ControllerSnapshot": "control.controller",
    "TransitionStatus": "control.metrics",
    "Backend": "sim.backend",
    "BackendState": "sim.backend",
    "KinematicBackend": "sim.backend",
    "MujocoBackend": "sim.physics",
    "RunConfig": "sim.runner",
    "RunResult": "sim.runner",
    "RunLoop": "sim.runner",
    "run": "sim.runner",
    "CertifyRow": "paper.certify",
    "SimLoop": "sim.sim_loop",
    # transitions predicted before they are made
    "TransitionPrediction": "studio.transition_preview",
    "predict_transition": "studio.transition_preview",
    "SwitchStrip": "studio.switch_strip",
    "predict_strip": "studio.switch_strip",
    # gaits for the legs that still work
    "Synthesis": "studio.synthesis",
    "SynthesisParams": "studio.synthesis",
    "synthesize": "studio.synthesis",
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
    "lookahead_target",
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
