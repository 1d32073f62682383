"""Lineages of a run: chains of teachers and students, agreement and drift.

A *lineage* is a chain of jobs of one seed from a first generation (taught by a scripted
human or a saved robot) to a last one, each job taught by the student of the one before
(conditions ``taught_by`` one another). A tree of conditions (one teacher, several students)
holds one lineage per leaf; the jobs they share belong to each.

Agreement compares what two robots did when asked for an object on the same probes
(:mod:`socialpoint.develop.probes`): the share of probes with the same answer. A student's
``agreement_teacher`` is with the robot that taught it, ``agreement_gen0`` with the first
generation of its lineage, and its ``drift`` is ``1 - agreement_gen0``; a lineage's drift
is its last generation's. Plain data in, plain data out: the notebook API
(:class:`socialpoint.population.api.Run`) makes tables of it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass


def agreement(a: Sequence[tuple[int, str, str]], b: Sequence[tuple[int, str, str]]) -> float | None:
    """Share of the probes (matched by index and asked object) on which two robots gave the
    same answer; None if they share no probe."""
    theirs = {(i, asked): ans for i, asked, ans in b}
    same = [ans == theirs[(i, asked)] for i, asked, ans in a if (i, asked) in theirs]
    return sum(same) / len(same) if same else None


@dataclass(frozen=True)
class Lineage:
    """One chain of jobs, first generation first.

    Attributes:
        name: The conditions of the chain, joined by ``" > "`` (the same for every seed).
        seed: Its seed.
        jobs: Its job ids, first generation first.
        generations: Each job's generation.
    """

    name: str
    seed: int
    jobs: tuple[str, ...]
    generations: tuple[int, ...]

    @property
    def leaf(self) -> str:
        """Its last job."""
        return self.jobs[-1]


def lineages(rows: Iterable[tuple[str, str, int, int, str]]) -> list[Lineage]:
    """Every lineage of a run from its ``lineage`` rows (job, condition, seed, generation,
    teacher_job; teacher_job ``""`` for a first generation): one per job that teaches no
    one, sorted by seed, then name. A job alone (no teacher job, no student) is a lineage of
    one generation."""
    by_job = {job: (cond, seed, gen, teacher) for job, cond, seed, gen, teacher in rows}
    taught = {t for _, _, _, t in by_job.values() if t}
    out = []
    for job in by_job:
        if job in taught:
            continue
        chain = [job]
        while by_job[chain[-1]][3] and by_job[chain[-1]][3] in by_job:
            chain.append(by_job[chain[-1]][3])
        chain.reverse()
        out.append(Lineage(name=" > ".join(by_job[j][0] for j in chain), seed=by_job[job][1],
                           jobs=tuple(chain), generations=tuple(by_job[j][2] for j in chain)))
    return sorted(out, key=lambda g: (g.seed, g.name))


__all__ = ["Lineage", "agreement", "lineages"]
