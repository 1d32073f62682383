"""Vocabularies: which word means what, read from a TOML file (paper §I.A.5-7).

A vocabulary maps each *meaning* — every object kind the world can hold, and the request
— to a *word* (speech reduced to a text token). It is data, never code: the default is
``socialpoint/data/vocabulary.toml``, and any other file (another language, nonsense
words) is used the same way. The humans speak and understand through it; the env codes
words as token ids in its order (0 is silence); a robot is given only the words (the
sounds it can hear and say, :attr:`Vocabulary.tokens`), never their meanings, which it
has to learn.

File format::

    [words]
    ball = "ball"
    block = "block"
    request = "give"

This module imports nothing of the simulator.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from socialpoint.contract import DEFAULT_WORDS, OBJECT_KINDS

#: The meaning of a request (give me ...); the other meanings are the object kinds.
REQUEST = "request"
#: Token 0: nothing said in this slot.
PAD_WORD = "<pad>"
#: Longest word.
MAX_WORD_LENGTH = 32


class VocabularyError(ValueError):
    """A vocabulary that cannot be used; the message names the file and the entry."""


@dataclass(frozen=True)
class Vocabulary:
    """Meaning -> word, in token order.

    Attributes:
        entries: ``(meaning, word)`` pairs; their order is the words' token order (token
            ``i + 1`` is ``entries[i]``'s word).
    """

    entries: tuple[tuple[str, str], ...]

    def __post_init__(self) -> None:
        entries = tuple(tuple(e) for e in self.entries)
        if not all(len(e) == 2 and isinstance(e[0], str) for e in entries):
            raise VocabularyError(f"entries must be (meaning, word) pairs, got {self.entries!r}")
        object.__setattr__(self, "entries", entries)
        problem = vocabulary_problem(dict(self.entries), [m for m, _ in self.entries])
        if problem:
            raise VocabularyError(f"words.{problem[0]}: {problem[1]}")

    @property
    def tokens(self) -> tuple[str, ...]:
        """The words by token id, :data:`PAD_WORD` first: all a listener is given."""
        return (PAD_WORD, *(w for _, w in self.entries))

    @property
    def meanings(self) -> tuple[str, ...]:
        """The meanings in token order."""
        return tuple(m for m, _ in self.entries)

    def word(self, meaning: str) -> str:
        """The word for ``meaning`` (an object kind or :data:`REQUEST`).

        Raises:
            KeyError: no word means ``meaning``.
        """
        for m, w in self.entries:
            if m == meaning:
                return w
        raise KeyError(f"no word means {meaning!r} (meanings: {list(self.meanings)})")

    def meaning(self, word: str) -> str | None:
        """What ``word`` means, or None for a word outside the vocabulary."""
        for m, w in self.entries:
            if w == word:
                return m
        return None

    def token_id(self, word: str) -> int:
        """The token id of ``word``.

        Raises:
            ValueError: not a word of this vocabulary.
        """
        try:
            return self.tokens.index(word, 1)
        except ValueError:
            raise ValueError(f"unknown word {word!r}; the vocabulary is "
                             f"{list(self.tokens[1:])}") from None

    def words_of(self, tokens: list[int] | tuple[int, ...]) -> list[str]:
        """The words of a token sequence, silence dropped."""
        return [self.tokens[t] for t in tokens if t != 0]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, as ``[meaning, word]`` pairs in token order (a JSON writer that sorts
        keys must not reorder the token ids); ``from_dict`` reads it back."""
        return {"words": [[m, w] for m, w in self.entries]}

    @classmethod
    def from_dict(cls, data: Any, *, where: str = "vocabulary") -> Vocabulary:
        """A vocabulary from ``{"words": {meaning: word, ...}}`` (a file's table, in its
        order) or ``{"words": [[meaning, word], ...]}`` (:meth:`to_dict`'s).

        Raises:
            VocabularyError: naming ``where`` and the bad entry.
        """
        words = data.get("words") if isinstance(data, dict) and set(data) == {"words"} else None
        if isinstance(words, list) and all(isinstance(p, list | tuple) and len(p) == 2
                                           and isinstance(p[0], str) for p in words):
            order = [m for m, _ in words]
            words = dict(words)
        elif isinstance(words, dict):
            order = list(words)
        else:
            raise VocabularyError(f"{where}: needs exactly one table, [words], mapping each "
                                  "meaning to its word")
        problem = vocabulary_problem(words, order)
        if problem:
            raise VocabularyError(f"{where}: words.{problem[0]}: {problem[1]}")
        return cls(entries=tuple((m, words[m]) for m in order))


def vocabulary_problem(words: dict[str, Any], order: list[str] | None = None
                       ) -> tuple[str, str] | None:
    """What is wrong with a meaning -> word table: ``(meaning, problem)``, or None.

    Args:
        words: Meaning -> word.
        order: The meanings in the order given (default: ``words``' own).
    """
    order = list(words) if order is None else order
    meanings = (*OBJECT_KINDS, REQUEST)
    for m in order:
        if m not in meanings:
            return m, f"unknown meaning {m!r}; the meanings are {list(meanings)}"
        if order.count(m) > 1:
            return m, "given twice"
        w = words[m]
        if (not isinstance(w, str) or not w or len(w) > MAX_WORD_LENGTH
                or any(c.isspace() for c in w) or w == PAD_WORD):
            return m, (f"a word must be one token of 1-{MAX_WORD_LENGTH} characters without "
                       f"spaces (not {PAD_WORD!r}), got {w!r}")
    missing = [m for m in meanings if m not in words]
    if missing:
        return missing[0], f"missing (every object kind and {REQUEST!r} need a word)"
    seen: dict[str, str] = {}
    for m in order:
        if words[m] in seen:
            return m, f"{words[m]!r} already means {seen[words[m]]!r}"
        seen[words[m]] = m
    return None


def load_vocabulary(path: str | Path) -> Vocabulary:
    """Read a vocabulary file.

    Raises:
        VocabularyError: the file cannot be read or parsed, or an entry is bad (naming it).
    """
    if not str(path).strip():
        raise VocabularyError(f"{str(path)!r} names no vocabulary file")
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise VocabularyError(f"{p}: cannot read the vocabulary ({exc.strerror})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise VocabularyError(f"{p}: not a TOML file ({exc})") from None
    except RecursionError:
        raise VocabularyError(f"{p}: not a TOML file (nested too deeply)") from None
    return Vocabulary.from_dict(data, where=str(p))


def _default() -> Vocabulary:
    text = resources.files("socialpoint").joinpath("data/vocabulary.toml").read_text("utf-8")
    return Vocabulary.from_dict(tomllib.loads(text), where="socialpoint/data/vocabulary.toml")


#: The vocabulary of ``socialpoint/data/vocabulary.toml`` (its words are
#: :data:`socialpoint.contract.DEFAULT_WORDS`).
DEFAULT_VOCABULARY: Vocabulary = _default()
if DEFAULT_VOCABULARY.tokens != DEFAULT_WORDS:             # read the same file
    raise VocabularyError("socialpoint/data/vocabulary.toml: its words do not match "
                          "socialpoint.contract.DEFAULT_WORDS")
