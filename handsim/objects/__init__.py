"""What the hand grasps: shapes as classes, and their insertion into a scene."""

from handsim.objects.scene import OBJECT_BODY, TABLE_GEOM, GraspObject, check_on_table, insert_object

__all__ = ["GraspObject", "insert_object", "check_on_table", "OBJECT_BODY", "TABLE_GEOM"]
