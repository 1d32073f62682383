"""Word tokens: what humans say and robots can utter (speech reduced to tokens, paper §I.A.5).

Token id 0 is the pad ("nothing said in this slot").
"""

from __future__ import annotations

from socialpoint.contract import PAD, VOCABULARY


def token_id(word: str) -> int:
    """Id of a word.

    Raises:
        ValueError: the word is not in :data:`VOCABULARY`.
    """
    try:
        return VOCABULARY.index(word)
    except ValueError:
        raise ValueError(f"unknown word {word!r}; vocabulary is {VOCABULARY[1:]}") from None


def words_of(tokens: list[int] | tuple[int, ...]) -> list[str]:
    """Words of a token sequence, pads dropped."""
    return [VOCABULARY[t] for t in tokens if t != PAD]
