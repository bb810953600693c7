"""The grasp task: the hand descends onto an object, closes its fingers through the neural IK,
squeezes, lifts and holds it; then the perturbation test. One code path for one run or a thousand.

The parts, each its own module:

- ``planner``: from the object's geometry and pose, each finger's contact, squeeze target and
  approach path, and the palm's pose (``plans``: a bounded cache a sweep shares).
- ``variant``: one scenario made ready to simulate: the object and its sensors in the scene, the
  perceived pose, the plan, the per-phase targets (``phases``: the table of phases).
- ``schedule``: a batch's fixed per-simulation phase tables and a pointer each (waiting = not advancing).
- ``closed_loop``: sensed contacts in, fingertip targets out (stop on touch, re-centre, force
  regulation, seeking, waits).
- ``health``: what retires a diverged simulation, and why.
- ``monitor``: the metrics per simulation, and the verdict (``row``: a sweep's row of them).
- ``evaluation``: the perturbation test after the hold.
- ``recording``: simulation 0's recording, a hook of the controller.
- ``controller``: ``GraspBatch``, the loop composing them in a ``mujoco.batch.Batch``.
- ``task``: ``GraspTask``, what ``handsim run`` drives: a batch of one with its recording.

Phases (durations from ``[motion]``): settle, descend (palm from ``approach_height`` above the
grasp pose to it, fingers open), close (each active fingertip along its planned approach path),
squeeze (to the squeeze targets), lift (palm up by ``lift_height``), hold. From the close on,
every tick whose targets moved (the plan's, or the closed loop's) runs the IK; otherwise the last
solution stands. ``ok`` is in docs/grasping.md: the lift, slip and turn in the hold, penetration,
sound physics, and the perturbation test.
"""

from handsim.grasp.controller import GraspBatch
from handsim.grasp.monitor import GraspMetrics, GraspMonitor, GraspOutcome
from handsim.grasp.row import GraspRow
from handsim.grasp.task import GraspTask
from handsim.grasp.variant import GraspVariant, perceive

__all__ = ["GraspVariant", "GraspBatch", "GraspMonitor", "GraspMetrics", "GraspOutcome", "GraspRow", "GraspTask",
           "perceive"]
