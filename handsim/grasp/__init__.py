"""The grasp task: the hand descends onto an object, closes its fingers through the neural IK,
squeezes, lifts and holds. One code path for one run or a thousand.

- :class:`GraspVariant` is one grasp scenario made ready to simulate: the object inserted into the
  scene with the contact sensors the monitor reads, the plan, and the per-tick schedule of palm and
  fingertip targets (the table of phases).
- :class:`GraspBatch` runs any number of variants at once in a ``mujoco.batch.Batch`` (the GIL
  released, threads across simulations): every control tick it reads ``(nsim, ...)`` arrays, runs
  one neural IK over every simulation's fingers (each row seeded by its own variant, so that a row
  does not depend on the rows beside it), writes the commands, steps, and updates the
  :class:`GraspMonitor`, which keeps the metrics per simulation.
- :class:`GraspTask` is what ``handsim run`` drives: one variant, a batch of one, with its recording.
  ``handsim sweep`` runs batches of many, without recordings; a sweep's row equals the single run
  of the same variant (tested).

Phases (durations from ``[motion]``): settle, descend (palm from ``approach_height`` above the
grasp pose to it, fingers open), close (each active fingertip along its planned approach path),
squeeze (to the squeeze targets), lift (palm up by ``lift_height``), hold. In the close and
squeeze every tick whose targets moved runs the IK; in the lift and hold the last solution stands.

Success: the object rises by at least ``min_lift``, moves at most ``max_slip`` relative to the
palm during the hold, no contact with it penetrates deeper than ``max_penetration``, and the
physics stays sound (finite, not reset by MuJoCo, no contact deeper than the divergence bound).
"""

from handsim.grasp.controller import GraspBatch
from handsim.grasp.monitor import GraspMonitor, GraspOutcome
from handsim.grasp.phases import PHASES, Phase, along, arc_lengths, min_jerk
from handsim.grasp.task import GraspTask
from handsim.grasp.variant import GraspVariant, perceive
from handsim.physics.sensors import add_contact_sensors

__all__ = ["GraspVariant", "GraspBatch", "GraspMonitor", "GraspOutcome", "GraspTask", "PHASES", "Phase", "min_jerk",
           "arc_lengths", "along", "add_contact_sensors", "perceive"]
