"""The scenario tables of each task kind (the tables every kind has are ``handsim.scenario.COMMON``).

Pure data, no MuJoCo: a scenario file is validated before anything heavy is imported.
"""

from __future__ import annotations

from handsim.scenario import COMMON, Check, Field, Schema, all_positive, between, non_negative, one_of, positive

__all__ = ["FINGER_PATH", "GRASP", "HAND_FINGERS"]

FINGER_PATH: Schema = {
    **COMMON,
    "finger": {
        "name": Field("string", "", doc="finger in the model ('' for the single finger)"),
        "lengths": Field("numbers", None, check=all_positive, length=3, doc="override (l1, l2, l3) [m]"),
        "coupling": Field("number", None, check=between(0, 1.5, lo_open=True), doc="override λ"),
    },
    "path": {
        "curve": Field("string", "paper", check=one_of("paper", "points"), doc="eq. (10) or explicit points"),
        "coefficients": Field("numbers", [-13.53, 0.86, 0.06], length=3, doc="(a, b, c) of y = a x² + b x + c [m]"),
        "x_start": Field("number", 0.100, doc="first x [m]"),
        "x_end": Field("number", 0.0, doc="last x [m]"),
        "points": Field("integer", 21, check=between(2, 100000), doc="number of targets on the curve"),
        "xy": Field("numbers", None, doc="explicit targets x0, y0, x1, y1, ... [m] when curve = 'points'"),
    },
    "control": {
        "settle_tolerance": Field("number", 1e-6, check=between(1e-9, 1e-3), doc="tip within this of the IK pose [m]"),
        "settle_speed": Field("number", 1e-3, check=positive, doc="joint speeds below this [rad/s]"),
        "min_hold": Field("number", 0.05, check=non_negative, doc="hold each target at least [s]"),
        "max_hold": Field("number", 1.0, check=positive, doc="hold each target at most [s]"),
    },
    "success": {
        "max_sim_error": Field("number", 5e-4, check=positive, doc="simulated tip within this of each target [m]"),
    },
}

HAND_FINGERS = ("index", "middle", "ring", "little", "thumb")


_HAND = ", ".join(repr(f) for f in HAND_FINGERS)
fingers_of_hand = Check(f"distinct names of {_HAND}",
                        lambda v: bool(v) and len(set(v)) == len(v) and all(f in HAND_FINGERS for f in v),
                        f"must list distinct fingers of {_HAND}")
pair = Check("[min, max] with 0 <= min < max", lambda v: 0 <= v[0] < v[1])


GRASP: Schema = {
    **COMMON,
    "object": {
        "shape": Field("string", check=one_of("cylinder", "sphere", "box"), doc="object shape"),
        "size": Field("numbers", check=all_positive,
                      doc="cylinder: (radius, half_length), axis along y; sphere: (radius,); box: (hx, hy, hz) [m]"),
        "mass": Field("number", check=positive, doc="mass [kg]"),
        "friction": Field("number", 1.0, check=non_negative, doc="sliding friction coefficient"),
        "position": Field("numbers", [0.0, 0.0], length=2, doc="(x, y) of its centre on the table [m]"),
    },
    "grasp": {
        "fingers": Field("strings", list(HAND_FINGERS), check=fingers_of_hand, doc="fingers that close on the object"),
        "grip_force": Field("number", 2.0, check=between(0, 50, lo_open=True), doc="normal force of each finger [N]"),
        "clearance": Field("number", 0.01, check=between(0, 0.05), doc="pre-contact distance from the surface [m]"),
        "gap": Field("numbers", [0.003, 0.03], length=2, check=pair, doc="palm height above the object, searched [m]"),
        "palm_offset": Field("number", 0.03, check=between(0, 0.1), doc="palm x offset over the object, searched ± [m]"),
        "contact_angle_max": Field("number", 1.0, check=between(0, 1.4), doc="contact below the equator up to [rad]"),
    },
    "motion": {
        "approach_height": Field("number", 0.08, check=between(0, 0.3), doc="palm starts this high above the grasp [m]"),
        "settle": Field("number", 0.2, check=non_negative, doc="duration of the settle phase, the hand high and open [s]"),
        "descend": Field("number", 0.6, check=positive, doc="duration of the palm's descent to the grasp pose [s]"),
        "close": Field("number", 0.8, check=positive, doc="duration of the fingers' approach paths [s]"),
        "squeeze": Field("number", 0.4, check=positive, doc="duration of the squeeze to the planned forces [s]"),
        "lift_height": Field("number", 0.12, check=between(0, 0.3), doc="how far the palm rises [m]"),
        "lift": Field("number", 1.0, check=positive, doc="duration of the lift [s]"),
        "hold": Field("number", 2.0, check=non_negative, doc="duration of the hold, the palm still [s]"),
        "control_rate": Field("number", 100.0, check=between(1, 1000), doc="IK and servo targets per second [Hz]"),
    },
    "success": {
        "min_lift": Field("number", 0.10, check=non_negative, doc="object raised at least [m]"),
        "max_slip": Field("number", 0.005, check=positive, doc="object moves relative to the palm during the hold at most [m]"),
        "max_penetration": Field("number", 0.002, check=positive, doc="deepest contact penetration [m]"),
    },
}



