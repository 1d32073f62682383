"""Perception: what a robot's camera detects, by two backends with one output.

A :class:`Detection` is (kind, owner, pixel centroid) in the robot's own image:

* kind  — ``effector`` (a robot fingertip), ``hand`` (a human hand), an object kind
  (``block``, ``ball``, ``cylinder``, ``disc``), or, on a table that shows presence
  (``WorldConfig.presence_cues``), ``body`` (a human at her seat) and ``face`` (her face,
  seen only while she is turned towards the table);
* owner — ``self`` (this robot's own effector), ``robot`` (another robot's
  effector), ``human`` (a human's hand, body or face) or ``object``.

Backends:

* ``render`` — pybullet renders the camera image (TinyRenderer); OpenCV converts
  it to HSV, thresholds each known colour, and takes the centroids of the
  connected components. This is the faithful path.
* ``project`` — the centres of the known bodies are projected analytically
  through the same view and projection matrices. This is the fast path; a test
  holds it to ``render`` where nothing else occludes: objects and hands within 1.5 px, a
  fingertip (partly hidden by its own finger) within 0.7% of the image width, at 156, 390
  and 780 px, with no bias.

Either backend's output passes, when the world is noisy, through the camera's
:class:`DetectionNoise` (pixel jitter fixed in angle, quantisation fixed in pixels,
missed detections; see docs/architecture.md, Noise).
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass

import cv2
import numpy as np

from socialpoint.contract import KINDS, OBJECT_KINDS, OWNERS, PRESENCE_KINDS  # noqa: E402  (re-exported)
from socialpoint.world.camera import Camera
from socialpoint.world.config import REFERENCE_WIDTH, NoiseConfig, equivalent_width
from socialpoint.world.scene import BODY_CUE_RGBA, FACE_RGBA, FINGER_RGBA, HAND_RGBA, KIND_RGBA


@dataclass(frozen=True)
class Detection:
    """One thing seen in a robot's image.

    Attributes:
        kind: One of :data:`KINDS`.
        owner: One of :data:`OWNERS`.
        u: Pixel column of the centroid (px, right).
        v: Pixel row of the centroid (px, down).
        area: Silhouette area in pixels (0 for the ``project`` backend).
    """

    kind: str
    owner: str
    u: float
    v: float
    area: int = 0


@dataclass(frozen=True)
class Entity:
    """Something a camera can see, as the world knows it (ground truth, never given to agents).

    Attributes:
        kind: One of :data:`KINDS`.
        position: World position of its centre (m).
        robot: Index of the robot owning it (effectors only), else None.
        corners: For a human's body and face, the corners (world, m; (8, 3)) of what a
            camera can see of it: it is seen only if all of them are in view, as ``render``
            drops a blob the image's edge cuts; else None (seen when its centre is).
    """

    kind: str
    position: np.ndarray
    robot: int | None = None
    corners: np.ndarray | None = None


def _owner(entity_kind: str, entity_robot: int | None, viewer: int) -> str:
    if entity_kind == "effector":
        return "self" if entity_robot == viewer else "robot"
    if entity_kind == "hand" or entity_kind in PRESENCE_KINDS:
        return "human"
    return "object"


def sort_detections(dets: list[Detection]) -> list[Detection]:
    """Deterministic order: by kind, owner, then row and column."""
    return sorted(dets, key=lambda d: (KINDS.index(d.kind), OWNERS.index(d.owner), d.v, d.u))


class ProjectVision:
    """Analytic backend: project entity centres through the camera matrices."""

    name = "project"

    def detect(self, camera: Camera, entities: list[Entity], viewer: int,
               image: np.ndarray | None = None) -> list[Detection]:
        """Detections of ``entities`` in ``camera`` for robot ``viewer``."""
        if not entities:
            return []
        uv, visible = camera.project(np.array([e.position for e in entities]))
        dets = [Detection(e.kind, _owner(e.kind, e.robot, viewer), float(uv[i, 0]),
                          float(uv[i, 1]))
                for i, e in enumerate(entities)
                if visible[i] and (e.corners is None or camera.holds_whole(e.corners))]
        return sort_detections(dets)


def _hue(rgba: tuple[float, float, float, float]) -> float:
    """OpenCV hue (0-180) of a colour."""
    h, _, _ = colorsys.rgb_to_hsv(*rgba[:3])
    return h * 180.0


class RenderVision:
    """Rendered backend: colour segmentation and connected-component centroids (OpenCV).

    Args:
        robots: Number of robots (each fingertip has its own colour).
        hue_tolerance: Half-width of each hue band (OpenCV hue units, 0-180).
        min_saturation: Pixels less saturated than this (0-255) are background.
        min_value: Pixels darker than this (0-255) are background.
        min_area: Components smaller than this are ignored as noise: pixels at the paper's
            780-px width, scaled with the square of the image's width (at least 1 px; an
            area at the same angle; at another aspect than 780:580, of its
            :func:`~socialpoint.world.config.equivalent_width`), so that a fingertip
            seen across the table at 156 px is still found where ``project`` puts it.
        presence: Also look for the humans' bodies and faces (a table that shows presence,
            ``WorldConfig.presence_cues``).
    """

    name = "render"

    def __init__(self, *, robots: int, hue_tolerance: float = 7.0, min_saturation: int = 110,
                 min_value: int = 60, min_area: int = 3, presence: bool = False) -> None:
        self.min_area = min_area
        self.min_saturation = min_saturation
        self.min_value = min_value
        bands: list[tuple[str, int | None, float]] = [
            *((kind, None, _hue(KIND_RGBA[kind])) for kind in OBJECT_KINDS),
            ("hand", None, _hue(HAND_RGBA)),
        ]
        bands += [("effector", r, _hue(FINGER_RGBA[r])) for r in range(robots)]
        if presence:
            bands += [("body", None, _hue(BODY_CUE_RGBA)), ("face", None, _hue(FACE_RGBA))]
        self._bands = bands
        # A lookup table from hue to band index (255 = none), hue wraps at 180.
        lut = np.full(256, 255, dtype=np.uint8)
        for i, (_, _, hue) in enumerate(bands):
            for h in range(180):
                d = min(abs(h - hue), 180 - abs(h - hue))
                if d <= hue_tolerance:
                    lut[h] = i
        self._lut = lut

    def labels(self, image: np.ndarray) -> np.ndarray:
        """Per-pixel band index (255 = background) of an RGB uint8 image."""
        hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
        labels = cv2.LUT(hsv[:, :, 0], self._lut)
        background = (hsv[:, :, 1] < self.min_saturation) | (hsv[:, :, 2] < self.min_value)
        labels[background] = 255
        return labels

    def detect(self, camera: Camera, entities: list[Entity], viewer: int,
               image: np.ndarray | None = None) -> list[Detection]:
        """Detections in a rendered ``image`` (uint8 HxWx3) of robot ``viewer``'s camera."""
        if image is None:
            raise ValueError("the render backend needs the camera image")
        want = (camera.cfg.height, camera.cfg.width, 3)
        if not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.shape != want:
            got = (f"{image.dtype} {image.shape}" if isinstance(image, np.ndarray)
                   else type(image).__name__)
            raise ValueError(f"the render backend needs this camera's RGB image, uint8 of "
                             f"shape {want}; got {got}")
        scale = equivalent_width(image.shape[1], image.shape[0]) / REFERENCE_WIDTH
        min_area = max(1, round(self.min_area * scale ** 2))
        labels = self.labels(image)
        dets: list[Detection] = []
        present = np.unique(labels)
        for band in present:
            if band == 255:
                continue
            kind, robot, _ = self._bands[int(band)]
            mask = (labels == band).astype(np.uint8)
            n, _, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
            for k in range(1, n):
                area = int(stats[k, cv2.CC_STAT_AREA])
                if area < min_area:
                    continue
                if kind in PRESENCE_KINDS and _cut_by_frame(stats[k], labels.shape):
                    continue              # a body or face cut by the frame: its centre is out
                # In the continuous image frame of Camera.project (pixel i spans [i, i+1]),
                # TinyRenderer samples column i at u = i and, its rows flipped, row j at
                # v = j + 1 (measured: a ball on the optical axis at every resolution).
                u, v = float(centroids[k, 0]), float(centroids[k, 1]) + 1.0
                dets.append(Detection(kind, _owner(kind, robot, viewer), u, v, area))
        return sort_detections(dets)


def _cut_by_frame(stat: np.ndarray, shape: tuple[int, ...]) -> bool:
    """Whether a component's bounding box (OpenCV stats row) touches the image's edge."""
    x, y, w, h = (int(stat[i]) for i in (cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP, cv2.CC_STAT_WIDTH,
                                           cv2.CC_STAT_HEIGHT))
    return x == 0 or y == 0 or x + w == shape[1] or y + h == shape[0]


class DetectionNoise:
    """What a real camera and blob tracker do to detections: jitter, quantisation, misses.

    The centroid jitter is Gaussian with a standard deviation of ``centroid_sd_px`` at
    the paper's 780-px width, scaled with the image width (the same angle at any
    resolution: lighting, vibration, the blob's shape; at another aspect, with its
    :func:`~socialpoint.world.config.equivalent_width`); the reported centroid is then put
    on a grid of ``centroid_quantum_px`` pixels (fixed in pixels, so a lower resolution
    loses precision), and each detection is missed with probability ``p_missed``.

    Args:
        rng: This camera's generator (a child of the episode's seed).
        noise: The magnitudes.
        width: Image width (px).
        height: Image height (px).
    """

    def __init__(self, rng: np.random.Generator, noise: NoiseConfig, *, width: int,
                 height: int) -> None:
        self.rng = rng
        #: Jitter standard deviation at this camera's resolution (px).
        self.sd = noise.centroid_sd_px * equivalent_width(width, height) / REFERENCE_WIDTH
        self.quantum = noise.centroid_quantum_px
        self.p_missed = noise.p_missed
        # The largest centroid inside the image that the observation's float32 keeps there.
        self._hi = np.nextafter(np.array([width, height], dtype=np.float32),
                                np.float32(0)).astype(np.float64)

    def apply(self, dets: list[Detection]) -> list[Detection]:
        """The detections as this camera reports them (two vectorised draws per call)."""
        n = len(dets)
        if n == 0:
            return dets
        jitter = self.rng.normal(0.0, self.sd, size=(n, 2))
        kept = self.rng.random(n) >= self.p_missed
        uv = np.array([(d.u, d.v) for d in dets]) + jitter
        uv = np.clip(uv, 0.0, self._hi)                         # the image holds the centroid
        if self.quantum > 0:
            uv = np.minimum((np.floor(uv / self.quantum) + 0.5) * self.quantum,
                            self._hi)                        # a cell cut by the image's edge
        out = uv.tolist()
        return sort_detections([Detection(d.kind, d.owner, out[i][0], out[i][1], d.area)
                                for i, d in enumerate(dets) if kept[i]])
