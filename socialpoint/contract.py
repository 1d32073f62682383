"""The observation/action vocabulary shared by the env and the agents.

Plain constants with no simulator import, so that ``socialpoint.agents`` can decode
observations without importing pybullet.
"""

from __future__ import annotations

#: Detection kinds (``det_kind`` holds 1 + index; 0 = empty slot).
KINDS: tuple[str, ...] = ("effector", "hand", "block", "ball")
#: Detection owners (``det_owner`` holds 1 + index; 0 = empty slot).
OWNERS: tuple[str, ...] = ("self", "robot", "human", "object")
#: Object kinds among :data:`KINDS`.
OBJECT_KINDS: tuple[str, ...] = ("block", "ball")
#: Touch sensors in the order of the ``touch`` observation.
TOUCH_SENSORS: tuple[str, ...] = ("front", "back", "left", "right")
#: Word tokens; id 0 is the pad ("nothing said in this slot").
VOCABULARY: tuple[str, ...] = ("<pad>", "ball", "block", "give")
PAD = 0
#: Nominal camera width (px) of the paper's camera; visual-field radii scale from it.
NOMINAL_WIDTH = 780
