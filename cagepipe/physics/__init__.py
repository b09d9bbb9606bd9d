"""Physics replay in MuJoCo: a scene from a polygon and a hand, a simulated pick, its outcome.

Nothing here renders, so MuJoCo's OpenGL backend is disabled before `mujoco` is first
imported: its GLFW probe runs a Python child that would outlive a terminated verb and print a
BrokenPipeError traceback into the verb's stderr (and costs an interpreter start per job).
A user's own `MUJOCO_GL` is kept.
"""

import os

os.environ.setdefault("MUJOCO_GL", "disable")
