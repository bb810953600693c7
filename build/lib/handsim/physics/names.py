"""The names by which the scenes' MJCF files and the code meet (everything else is read from the model)."""

__all__ = ["TABLE_GEOM", "OBJECT_BODY", "TIP_SITE"]

TABLE_GEOM = "table"  # the scenes' table: a box whose top is at z = 0 (models/hand/scene_grasp.xml)
OBJECT_BODY = "object"  # the grasped object's body and geom, inserted into the scene by handsim.objects.scene
TIP_SITE = "tip"  # a finger's fingertip site is "<finger>_tip" (a single finger's "tip"), as ik.mjcf reads it
