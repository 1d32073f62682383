"""Small matplotlib helpers shared by the develop report and the population plots.

No simulator import: ``socialpoint.population`` may use it.
"""

from __future__ import annotations

import io

import matplotlib.pyplot as plt

#: How plots name the constraint lifted at the start of each stage.
STAGE_NAMES = {"vision": "vision on (stage 2)", "objects": "objects (stage 3)",
               "others": "other agents (stage 4)", "words": "words (stage 5)"}


def png_bytes(fig: plt.Figure, *, dpi: int = 110) -> bytes:
    """Render a figure to PNG bytes and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()
