"""Lift-Constraint, Act, Saturate (LCAS) staging (paper §II.C, §IV.F).

Constraints on the robot's input are lifted one at a time, in the order of the
curriculum (:data:`socialpoint.curriculum.LIFT_ORDER`), when the current stage
saturates: few steps over a window of recent ones learnt something — a new schema, a new
post-condition, a post-condition probability that moved by more than
``probability_change``, or a re-run motor command that landed where the robot did not
expect (``DevelopmentalConfig.landing_surprise``). A stage whose curriculum entry
saturates on a *plateau* (``Stage.saturates``; stage 4, whose noisy pushes keep surprising
the robot about a third of the time however long it learns) saturates instead when what
it learns stops improving: its rate of surprises over the last ``plateau_window`` steps is
no lower than over the window before, less ``plateau_margin``.
Each lift is recorded with the step at which it happened. Constraints that no stage
of the curriculum lifts stay in force.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

from socialpoint.agents.perception import CONSTRAINTS
from socialpoint.curriculum import CURRICULUM, LAST_STAGE, LIFT_ORDER, check_held
from socialpoint.validation import MAX_STEPS, flag, integer, number, parts_problem

#: The stage that begins when a constraint is lifted (stage 1 has them all).
STAGE_OF_CONSTRAINT: dict[str, int] = {s.lifts: s.number for s in CURRICULUM if s.lifts}
#: The constraint whose lift begins a stage.
CONSTRAINT_OF_STAGE: dict[int, str] = {v: k for k, v in STAGE_OF_CONSTRAINT.items()}


@dataclass(frozen=True, kw_only=True)
class StagingConfig:
    """When a stage counts as saturated.

    Attributes:
        window: Steps over which novelty is counted.
        max_novel: The stage saturates when at most this many steps of the last
            ``window`` learnt something new (a schema or a post-condition).
        min_steps: Shortest stage, in steps.
        last_stage: Highest stage to reach (1 + number of constraints lifted), at most
            the curriculum's last stage.
        probability_change: A step also counts as learning when it moves a post-condition
            probability of an existing schema by more than this (None: only new schemas and
            new post-conditions count, the noise-free controller's saturation).
        see_presence: The "presence" constraint lifts with "objects" (stage 3): from then
            on the robot perceives who is at the table and who attends to it (issue 15),
            and its reaches for objects carry that in their contexts. Off: "presence" stays
            in force (the robots before presence existed).
        plateau_window: Steps per window of a stage that saturates on a plateau (its
            rate of surprises compared window by window, from the stage's start).
        plateau_margin: Such a stage saturates when the last window's rate of surprises
            is not below the window before's by more than this.
        held: Constraints held in force however far the staging goes: their stage still
            begins when the one before saturates (its lift is recorded, the experimenter
            sets up the stage, its success signal counts), but the robot never perceives
            what the lift would let in — a control that removes one input and nothing
            else (stage 4's: others never seen).
    """

    window: int = 40
    max_novel: int = 1
    min_steps: int = 60
    last_stage: int = 3
    probability_change: float | None = 0.1
    see_presence: bool = False
    plateau_window: int = 400
    plateau_margin: float = 0.02
    held: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        integer("window", self.window, lo=1, hi=MAX_STEPS)
        integer("min_steps", self.min_steps, lo=1, hi=MAX_STEPS)
        integer("max_novel", self.max_novel, lo=0, hi=self.window - 1)
        integer("last_stage", self.last_stage, lo=1, hi=LAST_STAGE)
        if self.probability_change is not None:
            number("probability_change", self.probability_change, lo=0.0, hi=1.0)
        flag("see_presence", self.see_presence)
        integer("plateau_window", self.plateau_window, lo=1, hi=MAX_STEPS)
        number("plateau_margin", self.plateau_margin, lo=0.0, hi=1.0)
        # any constraint the curriculum lifts (a robot saved at an earlier stage keeps its run's)
        object.__setattr__(self, "held", check_held(self.held, LAST_STAGE))


@dataclass
class Staging:
    """The robot's developmental stage and the constraints still in force."""

    cfg: StagingConfig = field(default_factory=StagingConfig)
    lifted: list[tuple[str, int]] = field(default_factory=list)
    _novel: deque = field(default_factory=deque)
    _stage_start: int = 0
    _windows: list = field(default_factory=list)   # surprises per closed plateau window
    _in_window: int = 0                            # surprises in the window under way

    @property
    def stage(self) -> int:
        """Current stage: 1 + the number of constraints lifted."""
        return 1 + len(self.lifted)

    @property
    def constrained(self) -> frozenset[str]:
        """Constraints still in force ("presence" goes with "objects" when the robot is
        made to see who is there; ``held`` ones always)."""
        done = {name for name, _ in self.lifted}
        if self.cfg.see_presence and "objects" in done:
            done.add("presence")
        return frozenset(c for c in CONSTRAINTS if c not in done or c in self.cfg.held)

    def observe(self, step: int, novel: bool) -> str | None:
        """Count one step's novelty; lift the next constraint if the stage saturated.

        Returns:
            The name of the constraint lifted at this step, or None.
        """
        self._novel.append(bool(novel))
        if len(self._novel) > self.cfg.window:
            self._novel.popleft()
        if self.stage >= self.cfg.last_stage:
            return None
        if CURRICULUM[self.stage - 1].saturates == "plateau":
            if not self._plateaued(step, novel):
                return None
        elif step - self._stage_start + 1 < self.cfg.min_steps or len(self._novel) < self.cfg.window:
            return None
        elif sum(self._novel) > self.cfg.max_novel:
            return None
        name = LIFT_ORDER[len(self.lifted)]
        self.lifted.append((name, step))
        self._novel.clear()
        self._windows.clear()
        self._in_window = 0
        self._stage_start = step + 1
        return name

    def _plateaued(self, step: int, novel: bool) -> bool:
        """Count a step of a stage that saturates on a plateau; True when a window has just
        closed whose rate of surprises is no lower than the window before's, less
        ``plateau_margin`` (at least ``min_steps`` into the stage). Windows are
        ``plateau_window`` steps of the robot's clock from the stage's start, and a rate is
        surprises per step of it (a step not counted — an episode's first, with no action
        before it — surprised nobody); a window whose last step was not counted closes at
        the next step counted."""
        w = self.cfg.plateau_window
        closed = False
        while (step - self._stage_start) // w > len(self._windows):   # a window went by
            self._close_window()
            closed = True
        self._in_window += bool(novel)
        if (step - self._stage_start + 1) % w == 0:
            self._close_window()
            closed = True
        if not closed or len(self._windows) < 2 or step - self._stage_start + 1 < self.cfg.min_steps:
            return False
        # in counts, not rates: a drop of exactly the margin is a plateau whatever the
        # counts (as rates, 112 after 120 was one and 2 after 10 was not, by rounding)
        drop = self._windows[-2] - self._windows[-1]
        return drop <= self.cfg.plateau_margin * w + 1e-9

    def _close_window(self) -> None:
        self._windows.append(self._in_window)
        self._in_window = 0

    def to_dict(self) -> dict:
        """JSON-ready state."""
        out = {"lifted": [[n, s] for n, s in self.lifted], "novel": [int(x) for x in self._novel],
                "stage_start": self._stage_start}
        if self._windows or self._in_window:        # (a plateau under way; else as before)
            out["windows"] = list(self._windows)
            out["in_window"] = self._in_window
        return out

    @classmethod
    def from_dict(cls, data: dict, cfg: StagingConfig) -> Staging:
        """Inverse of :meth:`to_dict`."""
        st = cls(cfg=cfg)
        problem = parts_problem(data, ("lifted", "novel", "stage_start", "windows", "in_window"),
                                "a saved staging")
        if problem:
            raise ValueError(problem)
        lifted = data["lifted"]
        if not isinstance(lifted, list) or len(lifted) > len(LIFT_ORDER):
            raise ValueError(f"staging lifted must be a list of at most {len(LIFT_ORDER)} "
                             f"[constraint, step] pairs, got {lifted!r}")
        last = 0
        for i, entry in enumerate(lifted):
            if not isinstance(entry, list | tuple) or len(entry) != 2:
                raise ValueError(f"staging lifted[{i}] must be [constraint, step], got {entry!r}")
            if entry[0] != LIFT_ORDER[i]:                     # the curriculum's order, no other
                raise ValueError(f"staging lifted[{i}] is {entry[0]!r}; the curriculum lifts "
                                 f"{LIFT_ORDER[i]!r} {'first' if i == 0 else 'next'}")
            last = integer(f"staging lifted[{i}] step", entry[1], lo=last)
        st.lifted = [(str(n), int(s)) for n, s in lifted]
        st._novel = deque(bool(x) for x in data["novel"])
        st._stage_start = int(data["stage_start"])
        # (a robot saved before plateaus were counted, in the middle of its stage 4, counts
        # the window under way from where it resumes)
        st._windows = [integer("staging windows", x, lo=0) for x in data.get("windows", [])]
        st._in_window = integer("staging in_window", data.get("in_window", 0), lo=0)
        return st
