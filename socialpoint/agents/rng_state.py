"""Saving and restoring numpy random generators exactly (for agent files)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from socialpoint.validation import parts_problem

__all__ = ["generator_from_state", "generator_state"]

#: Bit generators that can be restored (every generator of socialpoint's seed tree is a PCG64).
_BIT_GENERATORS = {"PCG64": np.random.PCG64}


def generator_state(rng: np.random.Generator) -> dict[str, Any]:
    """The JSON-ready state of a Generator's bit generator (its integers are exact in JSON)."""
    return dict(rng.bit_generator.state)


def generator_from_state(state: Mapping[str, Any]) -> np.random.Generator:
    """A Generator that continues exactly where the one saved by :func:`generator_state` was.

    Raises:
        ValueError: Unknown bit generator or a damaged state.
    """
    name = state.get("bit_generator") if isinstance(state, Mapping) else None
    if name not in _BIT_GENERATORS:
        raise ValueError(f"unknown bit generator {name!r} in the saved generator state")
    bit = _BIT_GENERATORS[name](0)
    problem = parts_problem(state, bit.state, f"a saved {name} generator state")
    if problem:
        raise ValueError(problem)
    try:
        bit.state = dict(state)
    except OverflowError:                   # (a number out of the bit generator's range)
        raise ValueError(f"damaged generator state: a number out of range in {dict(state)!r}"
                         ) from None
    except (TypeError, ValueError, KeyError) as exc:
        raise ValueError(f"damaged generator state: {exc}") from None
    return np.random.Generator(bit)
