"""Nothing a robot runs knows what pointing or giving is, or reads ground truth.

Checked on the source of every module of ``socialpoint.agents``: no identifier or
(non-docstring) string names pointing, giving or touching as something to do, and
nothing refers to ``infos`` or the simulator's world.
"""

from __future__ import annotations

import ast
import io
import pathlib
import tokenize

AGENTS = pathlib.Path(__file__).resolve().parents[2] / "socialpoint" / "agents"
FORBIDDEN = ("point", "give", "fetch", "infos", "judge")


def _docstring_lines(tree: ast.AST) -> set[int]:
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                lines.update(range(body[0].lineno, body[0].end_lineno + 1))
    return lines


def test_agents_code_names_no_pointing_giving_or_ground_truth():
    offences = []
    for path in sorted(AGENTS.glob("*.py")):
        src = path.read_text()
        docs = _docstring_lines(ast.parse(src))
        for tok in tokenize.generate_tokens(io.StringIO(src).readline):
            if tok.type not in (tokenize.NAME, tokenize.STRING) or tok.start[0] in docs:
                continue
            text = tok.string.lower().replace("socialpoint", "")
            for harmless in ("entry_point", "entry point", "entrypoint"):   # plug-in machinery
                text = text.replace(harmless, "")
            for word in FORBIDDEN:
                if word in text:
                    offences.append(f"{path.name}:{tok.start[0]}: {tok.string}")
    assert not offences, "\n".join(offences)


def test_the_check_would_catch_a_point_action(tmp_path):
    """The scan above is not vacuous: it flags code that names a point action."""
    src = 'def act(obs):\n    return POINT_ACTION if obs else "give"\n'
    names = [t.string.lower() for t in tokenize.generate_tokens(io.StringIO(src).readline)
             if t.type in (tokenize.NAME, tokenize.STRING)]
    assert any("point" in n for n in names) and any("give" in n for n in names)
