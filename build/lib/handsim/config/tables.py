"""The tables every task kind has: ``[scenario]``, ``[ik]`` and ``[recording]``."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from handsim.config.schema import Field, between, key, non_negative, one_of, table_schema

__all__ = ["ScenarioTable", "IKTable", "RecordingTable", "COMMON"]


@dataclass(frozen=True)
class ScenarioTable:
    """``[scenario]``: what the scenario is."""

    kind: str = key("string", doc="what the scenario does: one of the kinds in handsim.tasks.KINDS")
    model: str = key("string", doc="MJCF scene, relative to the scenario file")
    name: str = key("string", "", doc="scenario name (empty: the file's name without .toml)")
    description: str = key("string", "", doc="one line for people")
    seed: int = key("integer", 0, check=non_negative, doc="seed of the IK and of any noise")
    timestep: float = key("number", 0.0, check=between(0, 0.05), doc="physics timestep, 0 keeps the model's [s]")


@dataclass(frozen=True)
class IKTable:
    """``[ik]``: the solver and its settings."""

    solver: str = key("string", "neural", check=one_of("neural", "exact", "dls"),
                      doc="the paper's neural IK, the exact reference, or damped least squares")
    tolerance: float = key("number", 5e-4, check=between(1e-6, 0.01), doc="fingertip tolerance [m]")
    max_iterations: int = key("integer", 2000, check=between(1, 1e6),
                              doc="learning iterations per target (in a grasp: its first targets, learned from cold)")
    error: str = key("string", "plain", check=one_of("plain", "modified"),
                     doc="back-propagate the plain error (the gradient) or the modified error (Gauss-Newton)")


@dataclass(frozen=True)
class RecordingTable:
    """``[recording]``: what the recording holds."""

    rate: float = key("number", 100.0, check=between(1, 10000), doc="logging rate [Hz]")
    camera: bool = key("bool", False, doc="log MuJoCo-rendered frames")
    camera_rate: float = key("number", 5.0, check=between(0.1, 60), doc="rendered frames per simulated second [Hz]")


#: The tables every kind has.
COMMON: dict[str, Mapping[str, Field]] = {"scenario": table_schema(ScenarioTable), "ik": table_schema(IKTable),
                                          "recording": table_schema(RecordingTable)}
