"""``socialpoint develop``: train one robot with a helpful caregiver and, as the control,
with one who never fetches; evaluate both frozen; write the report and pictures."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from socialpoint.agents.developmental import DevelopmentalAgent
from socialpoint.agents.persistence import save_memory
from socialpoint.agents.staging import STAGE_OF_CONSTRAINT
from socialpoint.develop.evaluation import evaluate
from socialpoint.develop.report import schema_growth_png, schema_tables, visual_fields_png, write_gif
from socialpoint.develop.training import AGENT, DevelopConfig, TrainingResult, _object_names, make_env, train
from socialpoint.io import write_bytes_atomic, write_json_atomic, write_text_atomic
from socialpoint.world.config import HumanConfig


@dataclass
class DevelopmentOutcome:
    """A trained and evaluated robot."""

    config: DevelopConfig
    training: TrainingResult
    metrics: dict[str, Any]

    @property
    def agent(self) -> DevelopmentalAgent:
        """The trained agent."""
        return self.training.agent


def develop_one(cfg: DevelopConfig, *, on_step: Callable[[int], None] | None = None
                ) -> DevelopmentOutcome:
    """Train one robot from a newborn state, then evaluate it with its memory frozen."""
    training = train(cfg, on_step=on_step)
    return DevelopmentOutcome(cfg, training, evaluate(training.agent, cfg))


def stage_lifts(training: TrainingResult) -> dict[str, int]:
    """Stage reached -> the step its constraint was lifted (stage 1 starts at step 0)."""
    out = {"stage_1": 0}
    for name, step in training.lifts:
        out[f"stage_{STAGE_OF_CONSTRAINT[name]}"] = step
    return out


def build_report(main: DevelopmentOutcome, control: DevelopmentOutcome, wall: float
                 ) -> dict[str, Any]:
    """The ``report.json`` content."""
    agent = main.agent
    summary = agent.summary()
    m = main.metrics
    return {
        "seed": main.config.seed,
        "steps": main.config.steps,
        "vision": main.config.vision,
        "camera": list(main.config.camera),
        "stage_reached": summary["stage"],
        "stage_lifted_at_step": stage_lifts(main.training),
        "motor_fields": agent.n_motor_fields,
        "motor_schemas": summary["motor_schemas"],
        "motor_fields_mapped_to_vision": summary["motor_fields_mapped"],
        "visual_fields": summary["visual_fields"],
        "schemas": summary["schemas"],
        "general_schemas": summary["general_schemas"],
        "counter_examples": summary["counter_examples"],
        "reach_accuracy": m["reach_accuracy"],
        "touch_success_in_reach": m["touch_success_in_reach"],
        "pointing_rate_far": m["pointing_rate_far"],
        "pointing_rate_far_control": control.metrics["pointing_rate_far"],
        "touch_success_in_reach_control": control.metrics["touch_success_in_reach"],
        "eval_trials": m["eval_trials"],
        "control": {"p_help": control.config.p_help,
                    "stage_lifted_at_step": stage_lifts(control.training),
                    "schemas": control.agent.summary()["schemas"],
                    "counter_examples": control.agent.summary()["counter_examples"]},
        "p_help": main.config.p_help,
        "train_seconds": round(main.training.wall_seconds, 2),
        "wall_seconds": round(wall, 2),
        "config": _jsonable(asdict(main.config)),
    }


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    return x


# -- pictures of episodes -------------------------------------------------------------------


def _fields_overlay(img: np.ndarray, agent: DevelopmentalAgent) -> np.ndarray:
    out = img.copy()
    vf = agent.memory.visual_fields
    mapped = set(agent.motor_vision_map)
    r = max(1, int(round(vf.radius)))
    for f in range(len(vf)):
        u, v = vf.centre(f)
        colour = (230, 210, 40) if f in mapped else (200, 200, 200)
        cv2.circle(out, (int(u), int(v)), r, colour, 1, cv2.LINE_AA)
    return out


def record_episodes(agent: DevelopmentalAgent, cfg: DevelopConfig, *, episodes: int = 3,
                    steps: int = 3, view: tuple[int, int] = (390, 290)) -> list[np.ndarray]:
    """Frames of a few frozen-memory episodes with a helpful caregiver: far objects
    (the robot points, the caregiver fetches, the robot touches) and near ones."""
    from socialpoint.viz import caption, draw_detections, mosaic

    helper = HumanConfig(present=False, fetch=True, p_help=1.0, help_delay=cfg.help_delay)
    env = make_env(cfg, max_cycles=steps)
    world = env.world
    names = _object_names(cfg)
    frames: list[np.ndarray] = []
    label = {"text": ""}

    def grab(w: Any) -> None:
        img = w.camera_image(0)
        dets = w.detect(0, image=img)
        cam = draw_detections(_fields_overlay(img, agent), dets)
        cam = cv2.resize(cam, view, interpolation=cv2.INTER_AREA)
        top = w.top_view(view[1])
        frames.append(mosaic([caption(cam, "robot's camera: detections, visual fields"),
                              caption(top, label["text"])], height=view[1] + 22))

    world.frame_hook = grab
    world.hook_every = 8
    rng = np.random.default_rng(cfg.seed)
    for e in range(episodes):
        where = "far" if e < episodes - 1 else "in_reach"
        name = names[e % len(names)]
        layout = {o: (where if o == name else "off") for o in names}
        obs, _ = env.reset(seed=int(rng.integers(2**31)) if e == 0 else None,
                           options={"human": helper, "layout": layout})
        state = agent.initial_state()
        t = 0
        while env.agents:
            action, state = agent.step(obs[AGENT], 0.0, state, learn=False, mode="task")
            label["text"] = f"episode {e + 1}: {name} {where.replace('_', ' ')}, step {t + 1}"
            obs, _, _, _, _ = env.step({AGENT: action})
            t += 1
    world.frame_hook = None
    env.close()
    return frames


# -- the command ----------------------------------------------------------------------------


def run_develop(cfg: DevelopConfig, out: Path, *, progress: bool = True, video: bool = True,
                echo: Callable[[str], None] = print) -> dict[str, Any]:
    """Train and evaluate (helpful caregiver and control), write everything into ``out``."""
    from socialpoint.progress import Progress

    t0 = time.perf_counter()
    outcomes = {}
    for label, c in (("main", cfg), ("control", cfg.control())):
        title = "develop" if label == "main" else "control"
        with Progress(total=c.steps, label=f"{title} (p_help={c.p_help:g})",
                      enabled=progress) as bar:
            outcomes[label] = develop_one(c, on_step=lambda _s, b=bar: b.update(1))
    main, control = outcomes["main"], outcomes["control"]
    report = build_report(main, control, time.perf_counter() - t0)
    save_memory(main.agent.memory, out / "memory.json")
    save_memory(control.agent.memory, out / "memory_control.json")
    write_bytes_atomic(out / "schema_growth.png", schema_growth_png(
        {"helpful caregiver": main.training, "caregiver never fetches": control.training}))
    env = make_env(cfg, max_cycles=1)
    env.reset(seed=cfg.seed, options={"human": HumanConfig(present=False, fetch=False)})
    image = env.world.camera_image(0)
    env.close()
    write_bytes_atomic(out / "visual_fields.png", visual_fields_png(main.agent, image, cfg.camera))
    write_text_atomic(out / "schemas.txt", schema_tables(main.training))
    if video:
        frames = record_episodes(main.agent, cfg)
        if frames:
            write_gif(out / "episodes.gif", frames)
    report["wall_seconds"] = round(time.perf_counter() - t0, 2)
    write_json_atomic(out / "report.json", report)
    echo(f"stages lifted at {report['stage_lifted_at_step']}; reach {report['reach_accuracy']:.2f}, "
         f"touch {report['touch_success_in_reach']:.2f}, pointing at far objects "
         f"{report['pointing_rate_far']:.2f} (control {report['pointing_rate_far_control']:.2f}); "
         f"wrote {out}")
    return report
