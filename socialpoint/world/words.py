"""Word tokens: what humans say and robots can utter (speech reduced to tokens, paper §I.A.5).

Token id 0 is the pad ("nothing said in this slot"); the words and their ids come from a
:class:`~socialpoint.vocabulary.Vocabulary` (data, not code).
"""

from __future__ import annotations

from socialpoint.contract import PAD
from socialpoint.vocabulary import DEFAULT_VOCABULARY, Vocabulary

__all__ = ["PAD", "token_id", "words_of"]


def token_id(word: str, vocabulary: Vocabulary = DEFAULT_VOCABULARY) -> int:
    """Id of a word.

    Raises:
        ValueError: the word is not in the vocabulary.
    """
    return vocabulary.token_id(word)


def words_of(tokens: list[int] | tuple[int, ...],
             vocabulary: Vocabulary = DEFAULT_VOCABULARY) -> list[str]:
    """Words of a token sequence, pads dropped."""
    return vocabulary.words_of(tokens)
