"""The scenario tables of each task kind, one frozen dataclass per table, and each kind's config
(its tables, the common ones included). The schema that validates a file, and the reference in
docs/scenarios.md, are read from these declarations.

Pure data, no MuJoCo: a scenario file is validated before anything heavy is imported.
"""

from __future__ import annotations

from dataclasses import dataclass

from handsim.config.schema import (
    Check,
    Schema,
    all_positive,
    between,
    key,
    non_negative,
    one_of,
    positive,
    schema_of,
)
from handsim.config.tables import IKTable, RecordingTable, ScenarioTable
from handsim.objects.shapes import SHAPES

__all__ = ["FingerPathConfig", "GraspConfig", "FINGER_PATH", "GRASP"]

distinct = Check("distinct finger names of the model (empty: every finger)", lambda v: len(set(v)) == len(v),
                 "must list distinct finger names")
pair = Check("[min, max] with 0 <= min < max", lambda v: 0 <= v[0] < v[1])
all_nonnegative = Check("each >= 0", lambda v: all(x >= 0 for x in v), "must all be >= 0")


# -- finger_path -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class FingerTable:
    """``[finger]``: which finger of the model, and overrides of its parameters."""

    name: str = key("string", "", doc="finger in the model ('' for the single finger)")
    lengths: tuple[float, ...] | None = key("numbers", None, check=all_positive, length=3, doc="override (l1, l2, l3) [m]")
    coupling: float | None = key("number", None, check=between(0, 1.5, lo_open=True), doc="override λ")


@dataclass(frozen=True)
class PathTable:
    """``[path]``: the fingertip's targets."""

    curve: str = key("string", "paper", check=one_of("paper", "points"), doc="eq. (10) or explicit points")
    coefficients: tuple[float, ...] = key("numbers", [-13.53, 0.86, 0.06], length=3, doc="(a, b, c) of y = a x² + b x + c [m]")
    x_start: float = key("number", 0.100, doc="first x [m]")
    x_end: float = key("number", 0.0, doc="last x [m]")
    points: int = key("integer", 21, check=between(2, 100000), doc="number of targets on the curve")
    xy: tuple[float, ...] | None = key("numbers", None, doc="explicit targets x0, y0, x1, y1, ... [m] when curve = 'points'")


@dataclass(frozen=True)
class ControlTable:
    """``[control]``: when a target counts as reached by the servos."""

    settle_tolerance: float = key("number", 1e-6, check=between(1e-9, 1e-3), doc="tip within this of the IK pose [m]")
    settle_speed: float = key("number", 1e-3, check=positive, doc="joint speeds below this [rad/s]")
    min_hold: float = key("number", 0.05, check=non_negative, doc="hold each target at least [s]")
    max_hold: float = key("number", 1.0, check=positive, doc="hold each target at most [s]")


@dataclass(frozen=True)
class PathSuccessTable:
    """``[success]`` of a finger path."""

    max_sim_error: float = key("number", 5e-4, check=positive, doc="simulated tip within this of each target [m]")


@dataclass(frozen=True)
class FingerPathConfig:
    """A ``finger_path`` scenario: one finger's tip through a sequence of targets."""

    scenario: ScenarioTable
    ik: IKTable
    recording: RecordingTable
    finger: FingerTable
    path: PathTable
    control: ControlTable
    success: PathSuccessTable


# -- grasp -----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ObjectTable:
    """``[object]``: what is grasped, and where it rests."""

    shape: str = key("string", check=one_of(*SHAPES), doc="object shape")
    mass: float = key("number", check=positive, doc="mass [kg]")
    size: tuple[float, ...] = key("numbers", [], check=all_positive,
                                  doc="; ".join(f"{n}: {c.size_doc}" for n, c in SHAPES.items() if n != "mesh") + " [m]")
    mesh: str = key("string", "", doc="shape = 'mesh': the mesh file (STL, OBJ, PLY, OFF, GLB/GLTF), relative to the "
                                      "scenario file")
    scale: float = key("number", 1.0, check=positive, doc="shape = 'mesh': the file's units to metres (0.001 for mm)")
    rest: str = key("string", "auto", check=one_of("auto", "file", "stable"),
                    doc="shape = 'mesh': 'file' rests it as the file stands (+z up; a glTF file's own +y up turned to +z), "
                        "'stable' in its most probable stable pose (of equally probable ones the least tilted; let down "
                        "the slope where trimesh's facet lies on one; its yaw the file's), 'auto' as the file stands "
                        "where it rests so, else in its stable pose (said in the summary)")
    max_pieces: int = key("integer", 32, check=between(1, 256),
                          doc="shape = 'mesh': at most this many convex pieces when it must be decomposed (1: its "
                              "convex hull, not decomposed)")
    friction: float = key("number", 1.0, check=non_negative, doc="sliding friction coefficient")
    position: tuple[float, ...] = key("numbers", [0.0, 0.0], length=2, doc="(x, y) of its centre on the table [m]")
    yaw: float = key("number", 0.0, check=between(-3.1416, 3.1416), doc="its turn about the vertical through its centre "
                                                                         "[rad]")


@dataclass(frozen=True)
class GraspTable:
    """``[grasp]``: which fingers, how hard, and the planner's search."""

    type: str = key("string", "auto", check=one_of("auto", "enveloping", "wrap", "tripod", "pinch"),
                    doc="the grasp, by Feix et al.'s names: enveloping (the palm on the object: the gap searched 0 to 4 mm), "
                        "wrap (three or more fingers against the thumb, the palm clear), tripod (two), pinch (one); "
                        "auto: chosen from the object: the palm on it with three or more fingers wrapped (enveloping) where "
                        "the planner can place them (with fingers and gap left to it), else the fingertip grasp with the "
                        "most fingers it can place in the gap")
    fingers: tuple[str, ...] = key("strings", [], check=distinct,
                                   doc="fingers that close on the object, checked against the model's (empty: chosen "
                                       "from the object: the thumb and the most fingers side by side that the planner "
                                       "can place on it, nearest the thumb first)")
    grip_force: float = key("number", 0.0, check=between(0, 50),
                            doc="normal force of each pressing finger [N]; 0: from the load, as a person grips: friction "
                                "carries the weight, the perturbation test's push and twist and the lift's acceleration 1.5 "
                                "times over (0.5 to 5 N a finger)")
    clearance: float = key("number", 0.01, check=between(0, 0.05), doc="pre-contact distance from the surface [m]")
    gap: tuple[float, ...] = key("numbers", [0.003, 0.07], length=2, check=pair,
                                 doc="palm distance from the object, searched from the nearest [m]")
    palm_offset: float = key("number", 0.06, check=between(0, 0.1),
                             doc="palm offset along the fingers over the object, searched ± [m]")
    contact_angle_max: float = key("number", 1.0, check=between(0, 1.4), doc="contact below the equator up to [rad]")
    abduction: str = key("string", "converge", check=one_of("parallel", "converge"),
                         doc="parallel: the fingers' planes stay parallel (MCP abduction 0); converge: around an object "
                             "every plane through whose axis cuts it alike (a sphere, an apple; a can from above) each "
                             "finger's MCP abduction turns its plane through the axis, so that it presses along the "
                             "surface normal, and elsewhere parallel")
    approach: str = key("string", "auto", check=one_of("auto", "top", "side"),
                        doc="top: the palm down onto the object; side: the palm facing it, the fingers' row upright, "
                            "as a person takes a bottle; auto: from the side first for an object that stands upright "
                            "(taller than it is wide across its narrowest, by more than a millimetre), else from above "
                            "first")
    recentre: bool = key("bool", True, doc="closed loop: the first touch re-centres the palm on the object sensed "
                                            "off its perceived pose")
    load_coupling: bool = key("bool", True,
                              doc="closed loop: in the lift and the hold the grip rises with the load each finger "
                                  "feels (the upward part of the net force of its contacts on the object) beyond what the plan "
                                  "was sized for, as a person's does: every finger's force scaled alike, a pressing "
                                  "finger at most 5 N (false: the planned forces throughout)")
    loop: str = key("string", "closed", check=one_of("open", "closed"),
                    doc="open: follow the plan; closed: stop each finger where it touches, then, in the squeeze and "
                        "lift, reach its planned normal force by moving its target along the sensed contact normal")


@dataclass(frozen=True)
class MotionTable:
    """``[motion]``: the phases' durations and the palm's path."""

    approach_height: float = key("number", 0.08, check=between(0, 0.3), doc="palm starts this high above the grasp [m]")
    settle: float = key("number", 0.2, check=non_negative, doc="duration of the settle phase, the hand high and open [s]")
    descend: float = key("number", 0.6, check=positive, doc="duration of the palm's descent to the grasp pose [s]")
    close: float = key("number", 0.8, check=positive, doc="duration of the fingers' approach paths [s]")
    squeeze: float = key("number", 0.4, check=positive, doc="duration of the squeeze to the planned forces [s]")
    lift_height: float = key("number", 0.12, check=between(0, 0.3), doc="how far the palm rises [m]")
    lift: float = key("number", 1.0, check=positive, doc="duration of the lift [s]")
    hold: float = key("number", 2.0, check=non_negative, doc="duration of the hold, the palm still [s]")
    control_rate: float = key("number", 100.0, check=between(1, 1000), doc="IK and servo targets per second [Hz]")
    ik_iterations: int = key("integer", 200, check=between(1, 1e6),
                             doc="IK learning iterations per control tick at most (and at most [ik] max_iterations); a "
                                 "target that needs more goes on learning next tick")


@dataclass(frozen=True)
class GraspSuccessTable:
    """``[success]`` of a grasp."""

    min_lift: float = key("number", 0.10, check=non_negative, doc="object raised at least [m]")
    max_slip: float = key("number", 0.005, check=positive, doc="object moves relative to the palm during the hold at most [m]")
    max_penetration: float = key("number", 0.002, check=positive,
                                 doc="deepest penetration of the object by a rigid part: a bone, the palm, the table (a "
                                     "fingertip pad may sink as deep as its pulp, from the model, for 70 ms on end) [m]")
    max_rotation: float = key("number", 0.0873, check=positive,
                              doc="object turns relative to the palm during the hold at most (5°) [rad]")
    max_lift_slip: float = key("number", 0.01, check=positive,
                               doc="object moves relative to the palm during the lift at most: the pads settle under "
                                   "the load by millimetres, a centimetre is the object sliding through the fingers [m]")
    max_lift_rotation: float = key("number", 0.1745, check=positive,
                                   doc="object turns relative to the palm during the lift at most (10°) [rad]")
    max_table_force: float = key("number", 5.0, check=positive,
                                 doc="the hand's total normal force on the table over the run at most (a hand "
                                     "resting its weight, about 4 N, on the table, not jammed into it) [N]")
    max_finger_force: float = key("number", 5.0, check=positive,
                                  doc="two fingers' total normal force on each other over the run at most (fingers "
                                      "side by side may touch; jammed into each other they hold each other back: the "
                                      "table's bound) [N]")


@dataclass(frozen=True)
class EvaluationTable:
    """``[evaluation]``: the perturbation test after the hold (part of ``ok``) and the palm shake
    reported beside it (handsim/grasp/evaluation.py)."""

    perturbation: bool = key("bool", True, doc="push the held object along ±x, ±y, ±z and twist it about x, y, z after "
                                               "the hold, part of ok")
    perturbation_g: float = key("number", 1.0, check=between(0, 10),
                                doc="the push, in multiples of the object's weight: the net force on it (gravity is "
                                    "cancelled during the trials, as DexGraspBench does)")
    torque_arm: float = key("number", 0.02, check=between(0, 0.2),
                            doc="the twist trials' torque is perturbation_g × the weight × this arm [m] (0: none)")
    duration: float = key("number", 1.0, check=between(0.01, 10), doc="each push, and the shake, lasts [s]")
    max_displacement: float = key("number", 0.02, check=positive, doc="the object moves relative to the palm at most [m]")
    max_rotation: float = key("number", 0.2618, check=positive, doc="and turns at most (15°) [rad]")
    shake: float = key("number", 0.02, check=between(0, 0.1),
                       doc="palm shake amplitude, along each axis, reported (0: no shake trials) [m]")
    shake_frequency: float = key("number", 2.0, check=between(0.1, 20), doc="palm shake frequency [Hz]")


@dataclass(frozen=True)
class PerceptionTable:
    """``[perception]``: what the planner is told of the object's pose and mass. The physics has the true ones
    (``[object] position``, axes aligned); the planner is told it shifted by ``position_error`` and
    turned by ``yaw_error``, plus noise drawn from the scenario's seed."""

    position_error: tuple[float, ...] = key("numbers", [0.0, 0.0], length=2, doc="(dx, dy) told to the planner [m]")
    yaw_error: float = key("number", 0.0, check=between(-3.1416, 3.1416), doc="yaw told to the planner [rad]")
    noise: tuple[float, ...] = key("numbers", [0.0, 0.0], length=2, check=all_nonnegative,
                                   doc="(σ_xy [m], σ_yaw [rad]) of Gaussian errors added, from the seed")
    mass_error: float = key("number", 0.0, check=between(-0.9, 9.0),
                            doc="relative error of the mass told to the planner, which sizes the grip from it "
                                "(-0.5: told half the mass; the physics keeps the true one)")


@dataclass(frozen=True)
class SensingTable:
    """``[sensing]``: what the hand's closed loop feels of its contacts (handsim/grasp/touch.py),
    a human fingertip's by default; the noise drawn from the scenario's seed, afresh each control
    tick. The verdict reads the physics, not this."""

    threshold: float = key("number", 0.001, check=between(0, 1),
                           doc="a contact is felt from this normal force [N] (a fingertip feels under 1 mN: "
                               "Johansson & Vallbo 1979)")
    force_noise: float = key("number", 0.07, check=between(0, 1),
                             doc="the felt force's relative standard deviation (the fingers' force JND, 5–10%: "
                                 "Pang, Tan & Durlach 1991)")
    position_noise: float = key("number", 0.001, check=between(0, 0.02),
                                doc="the felt contact point's standard deviation along each axis [m] (a fingertip "
                                    "localises a touch to about a millimetre: Weinstein 1968)")
    normal_noise: float = key("number", 0.12, check=between(0, 1),
                              doc="the felt contact direction's standard deviation about each axis across it [rad] "
                                  "(7°: the finger pad's force-direction threshold, Panarese & Edin 2011)")
    reaction_time: float = key("number", 0.0, check=between(0, 0.5),
                               doc="on its first touch the hand waits this long, reading it, before the palm "
                                   "re-centres on its mean felt point and direction [s] (0: at once, from the touch's "
                                   "first tick; a person's grip responds 60–80 ms after a touch, Johansson & Westling "
                                   "1987, but waiting 70 ms the pinch lost 2 of 20 noise seeds: the touching finger "
                                   "rolls the 50 g sphere meanwhile)")


@dataclass(frozen=True)
class GraspConfig:
    """A ``grasp`` scenario: the hand descends onto an object, grasps, lifts and holds it."""

    scenario: ScenarioTable
    ik: IKTable
    recording: RecordingTable
    object: ObjectTable
    grasp: GraspTable
    motion: MotionTable
    success: GraspSuccessTable
    evaluation: EvaluationTable
    perception: PerceptionTable
    sensing: SensingTable


FINGER_PATH: Schema = schema_of(FingerPathConfig)
GRASP: Schema = schema_of(GraspConfig)
