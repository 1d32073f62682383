"""Pictures of the table: camera views with detections drawn, mosaics."""

from __future__ import annotations

import cv2
import numpy as np

from socialpoint.world.vision import Detection

#: Drawing colours (RGB) per detection kind.
KIND_COLOURS = {"effector": (255, 230, 0), "hand": (0, 200, 0), "block": (255, 40, 40),
                "ball": (40, 90, 255), "cylinder": (140, 215, 25), "disc": (130, 40, 240)}


def draw_detections(image: np.ndarray, detections: list[Detection]) -> np.ndarray:
    """A copy of ``image`` with each detection's centroid circled and labelled."""
    out = image.copy()
    scale = max(0.3, image.shape[1] / 800)
    for d in detections:
        c = (int(round(d.u)), int(round(d.v)))
        colour = KIND_COLOURS.get(d.kind, (255, 255, 255))
        cv2.circle(out, c, max(4, int(10 * scale)), (255, 255, 255), 2, cv2.LINE_AA)
        cv2.circle(out, c, 2, colour, -1, cv2.LINE_AA)
        label = d.kind if d.owner in ("object", "human") else f"{d.kind}:{d.owner}"
        cv2.putText(out, label, (c[0] + 6, c[1] - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.4 * scale + 0.1,
                    (255, 255, 255), 1, cv2.LINE_AA)
    return out


def caption(image: np.ndarray, text: str, *, scale: float = 0.5) -> np.ndarray:
    """A copy of ``image`` with a caption bar on top (``scale``: OpenCV font scale)."""
    height = int(round(44 * scale))
    bar = np.full((height, image.shape[1], 3), 30, np.uint8)
    cv2.putText(bar, text, (6, int(round(32 * scale))), cv2.FONT_HERSHEY_SIMPLEX, scale,
                (240, 240, 240), 1 if scale < 0.6 else 2, cv2.LINE_AA)
    return np.concatenate([bar, image], axis=0)


def mosaic(images: list[np.ndarray], height: int = 290) -> np.ndarray:
    """Images side by side, each scaled to ``height`` px."""
    scaled = []
    for img in images:
        w = int(round(img.shape[1] * height / img.shape[0]))
        scaled.append(cv2.resize(img, (w, height), interpolation=cv2.INTER_AREA))
    return np.concatenate(scaled, axis=1)
