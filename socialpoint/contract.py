"""The observation/action vocabulary shared by the env and the agents.

Plain constants with no simulator import, so that ``socialpoint.agents`` can decode
observations without importing pybullet.
"""

from __future__ import annotations

import tomllib
from importlib import resources

#: Detection kinds (``det_kind`` holds 1 + index; 0 = empty slot). ``body`` and ``face`` are a
#: human's body at its seat and her face turned towards the table (seen only on tables that
#: show presence, ``WorldConfig.presence_cues``).
KINDS: tuple[str, ...] = ("effector", "hand", "block", "ball", "cylinder", "disc", "body", "face")
#: Kinds that show a human is there (``body``) and attends to the table (``face``).
PRESENCE_KINDS: tuple[str, ...] = ("body", "face")
#: Detection owners (``det_owner`` holds 1 + index; 0 = empty slot).
OWNERS: tuple[str, ...] = ("self", "robot", "human", "object")
#: Object kinds among :data:`KINDS`.
OBJECT_KINDS: tuple[str, ...] = ("block", "ball", "cylinder", "disc")
#: Touch sensors in the order of the ``touch`` observation.
TOUCH_SENSORS: tuple[str, ...] = ("front", "back", "left", "right")
#: Token id 0: nothing said in this slot (the words are data: :mod:`socialpoint.vocabulary`).
PAD = 0


def _default_words() -> tuple[str, ...]:
    text = resources.files("socialpoint").joinpath("data/vocabulary.toml").read_text("utf-8")
    return ("<pad>", *(str(w) for w in tomllib.loads(text)["words"].values()))


#: The words of the default vocabulary by token id (``socialpoint/data/vocabulary.toml``),
#: without their meanings: what a robot made for the default table hears and may say.
DEFAULT_WORDS: tuple[str, ...] = _default_words()
#: Nominal camera width (px) of the paper's camera; visual-field radii scale from it.
NOMINAL_WIDTH = 780
#: The most motor fields an arm may have (``ArmConfig``), and so a policy's seat
#: (``PolicyContext``): a 0.5-degree arm has 95,665; 0.001 degrees would be 2.3e10, which
#: hung building them.
MAX_MOTOR_FIELDS = 100_000
