"""Every documented example as written: the ```python blocks of README.md and docs/*.md, each file's in
order as one script in a fresh folder (as a reader who copies them one after the other), and every
``gbds`` command of their ```bash blocks through the parser, the quick ones run as well.

The few that cannot run here are listed below, each with why.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import pytest

from gbds.cli.main import build_parser, join_negative_values
from tests.conftest import warm

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


class Block(NamedTuple):
    """A fenced code block of a document."""

    path: Path
    line: int  # the fence's line, 1-based
    lang: str
    text: str


#: Python blocks that cannot run here, by their document and first line, each with why.
CANNOT_RUN = {
    ("docs/api.md", "from gbds.viewer import LiveView"): (
        "serves the live view on a port until the run ends: tests/test_live.py drives it in a browser"
    ),
    ("docs/api.md", "from gbds.experiments import reproduce, ExperimentProtocol"): (
        "the quick protocol still runs for minutes: tests/test_experiments.py runs it on smaller budgets"
    ),
}
#: ``gbds`` commands of the bash blocks run as written (the others are only parsed: they run for
#: minutes, need a browser or a Dask scheduler, or files of the reader's own, such as line.csv).
RUN_COMMANDS = (
    "gbds robots",
    "gbds info coman",
    "gbds info coman --frames --home -0.1,0,0,0,0,0,0,0,-0.5",
    "gbds info panda --json",
    "gbds explore coman --out runs/a",
    "gbds explore coman --out runs/a --resume",
    "gbds explore --out runs/a --resume --samples 2e5",
    "gbds evaluate runs/a --targets behind1 --json",
    "gbds replay runs/a --html a.html",
    "gbds export runs/a coman.npz",
    "gbds plot runs/a",
)


def blocks(path: Path) -> list[Block]:
    """The fenced code blocks of a Markdown file.

    Args:
        path: the file.

    Returns:
        Its blocks in order.
    """
    found: list[Block] = []
    lang: str | None = None
    start = 0
    lines: list[str] = []
    for i, line in enumerate(path.read_text().splitlines(), 1):
        fence = re.match(r"^```(\w*)\s*$", line)
        if fence and lang is None:
            lang, start, lines = fence.group(1), i, []
        elif line.startswith("```") and lang is not None:
            found.append(Block(path, start, lang, "\n".join(lines) + "\n"))
            lang = None
        elif lang is not None:
            lines.append(line)
    return found


def _name(path: Path) -> str:
    return str(path.relative_to(ROOT))


def _own_file(block: Block) -> bool:
    """Whether a block is a script of its own: a module (it starts with its docstring) or a main program
    (multiprocessing's workers import it again)."""
    return block.text.startswith('"""') or 'if __name__ == "__main__":' in block.text


def scripts(path: Path) -> list[tuple[str, str]]:
    """A document's python blocks as the scripts a reader would run: each block of its own alone, the
    others one after the other in one script; the ones that cannot run left out.

    Args:
        path: the document.

    Returns:
        (where, the script's text) for each, ``where`` the document and the first block's line.
    """
    alone, together = [], []
    for b in blocks(path):
        if b.lang != "python" or (_name(path), b.text.splitlines()[0]) in CANNOT_RUN:
            continue
        where = f"{_name(path)}:{b.line}"
        if _own_file(b):
            alone.append((where, b.text))
        else:
            together.append((where, f"# {where}\n{b.text}"))
    joined = [(together[0][0], "\n".join(t for _, t in together))] if together else []
    return joined + alone


def gbds_commands(text: str) -> list[str]:
    """The ``gbds`` command lines of a shell block: comments dropped, continuations joined, the body of a
    ``for s in 0 1 ...; do ...; done`` loop with its first value.

    Args:
        text: the block.

    Returns:
        The commands, starting with ``gbds``.
    """
    commands = []
    for line in text.replace("\\\n", " ").splitlines():
        loop = re.match(r"for (\w+) in (\S+).*?; do (.*?); done", line)
        if loop:
            line = loop.group(3).replace(f"${loop.group(1)}", loop.group(2))
        line = re.sub(r"\s+#.*", "", line).strip()
        if line.startswith("gbds "):
            commands.append(" ".join(line.split()))
    return commands


def _shell_commands() -> list[tuple[str, str]]:
    return [
        (_name(b.path), c)
        for path in DOCS
        for b in blocks(path)
        if b.lang in ("bash", "sh")
        for c in gbds_commands(b.text)
    ]


def test_the_documents_have_examples() -> None:
    langs = [b.lang for path in DOCS for b in blocks(path)]
    assert langs.count("python") >= 15 and langs.count("bash") >= 8
    assert all((doc, first) in {(_name(p), b.text.splitlines()[0]) for p in DOCS for b in blocks(p)}
               for doc, first in CANNOT_RUN)  # fmt: skip
    assert set(RUN_COMMANDS) <= {c for _, c in _shell_commands()}


@pytest.mark.parametrize("command", sorted({c for _, c in _shell_commands()}))
def test_every_documented_command_parses(command: str) -> None:
    parser = build_parser()
    argv = join_negative_values(parser, shlex.split(command)[1:])
    args = parser.parse_args(argv)
    assert callable(args.func)


@warm
@pytest.mark.parametrize("doc", [p for p in DOCS if scripts(p)], ids=_name)
def test_python_examples_run_as_written(doc: Path, tmp_path: Path) -> None:
    for i, (where, text) in enumerate(scripts(doc)):
        script = tmp_path / f"example{i}.py"
        script.write_text(text)
        res = subprocess.run(
            [sys.executable, script.name],
            cwd=tmp_path,
            env={**os.environ, "MPLBACKEND": "Agg"},
            capture_output=True,
            text=True,
            timeout=900,
            check=False,
        )
        assert res.returncode == 0, f"{where}:\n{res.stderr[-3000:]}"


@warm
def test_the_readme_tour_runs_as_written(tmp_path: Path) -> None:
    for command in RUN_COMMANDS:
        res = subprocess.run(
            [sys.executable, "-m", "gbds.cli", *shlex.split(command)[1:]],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=900,
            check=False,
        )
        assert res.returncode == 0, f"{command}:\n{res.stderr[-2000:]}"
