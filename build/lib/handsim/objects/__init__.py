"""What the hand grasps: shapes as classes (``shapes/``, one file each), the object (``body``), and
its insertion into a scene (``scene``, which needs MuJoCo: import it where a scene is built)."""
