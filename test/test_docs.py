"""Every code block of README.md and docs/*.md either runs or says why it does not.

A ```python, ```bash or ```sh block runs here unless the line right above it is a
marker ``<!-- not run: REASON -->`` with a reason (a Jazzy install, hardware, a running
node, a benchmark that takes minutes). Python blocks are executed in a fresh namespace.
Shell blocks run in a subprocess from a temporary directory with this interpreter's bin
directory first on PATH; only cheap, safe commands may run unmarked: each command must be
``blind-search-ik solve|batch|reach ...`` (a reach study in a doc is a small one), or end
in ``--help``.
Anything else without a marker fails the test, so no block can go stale unnoticed.
"""

import glob
import os
import re
import shlex
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FILES = [os.path.join(ROOT, "README.md")] + sorted(glob.glob(os.path.join(ROOT, "docs", "*.md")))
RUN_LANGS = ("python", "bash", "sh")
MARKER = re.compile(r"^<!-- not run: (\S.*?) -->$")
FENCE = re.compile(r"^```(\w*)\s*$")
CHEAP = ("solve", "batch", "reach")


def code_blocks(path: str) -> list:
    """``(line, language, code, marker_reason)`` of every fenced block of a Markdown file
    (line: 1-based, of the opening fence; marker_reason None without a marker)."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    blocks, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        start, lang = i, m.group(1)
        j = i + 1
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        above = next((lines[k] for k in range(start - 1, -1, -1) if lines[k].strip()), "")
        marker = MARKER.match(above.strip())
        blocks.append((start + 1, lang, "\n".join(lines[start + 1:j]) + "\n",
                       marker.group(1) if marker else None))
        i = j + 1
    return blocks


def all_blocks() -> list:
    out = []
    for path in FILES:
        for line, lang, code, reason in code_blocks(path):
            if lang in RUN_LANGS:
                out.append(pytest.param(path, line, lang, code, reason,
                                        id=f"{os.path.relpath(path, ROOT)}:{line}"))
    return out


def shell_commands(code: str) -> list:
    """The commands of a shell block: its lines joined at ``\\``, comments and blanks dropped."""
    text = code.replace("\\\n", " ")
    out = []
    for line in text.split("\n"):
        line = line.split(" #", 1)[0].strip()
        if line and not line.startswith("#"):
            out.append(line)
    return out


def cheap(command: str) -> bool:
    """A command safe and quick to run here: ``blind-search-ik solve|batch|reach ...`` or
    ``... --help``."""
    words = shlex.split(command)
    if any(w in ("&&", "||", ";", "|", "&", ">", ">>") for w in words):
        return False
    if words and words[-1] == "--help":
        return True
    return len(words) >= 2 and words[0] == "blind-search-ik" and words[1] in CHEAP


def test_every_doc_file_is_found():
    """README.md and the docs/ files the README links to are all read."""
    names = {os.path.basename(p) for p in FILES}
    for name in ("README.md", "interfaces.md", "goals_ros.md", "parameters.md",
                 "ros2_control.md", "algorithm.md", "performance.md", "reliability.md",
                 "testing.md", "architecture.md"):
        assert name in names, name


@pytest.mark.parametrize("path,line,lang,code,reason", all_blocks())
def test_code_block_runs_or_says_why_not(path, line, lang, code, reason, tmp_path):
    """An unmarked block runs: python executed, shell commands that are cheap and safe run
    with exit status 0; a block that cannot run here carries a marker with its reason."""
    where = f"{os.path.relpath(path, ROOT)}:{line}"
    if reason is not None:
        assert reason.strip(), f"{where}: the not-run marker needs a reason"
        return
    if lang == "python":
        exec(compile(code, where, "exec"), {"__name__": "doc_block"})  # noqa: S102
        return
    commands = shell_commands(code)
    assert commands, f"{where}: an empty shell block"
    for command in commands:
        assert cheap(command), (
            f"{where}: {command!r} is not a cheap, safe command (blind-search-ik solve/batch/reach, "
            f"or --help); run it elsewhere and put '<!-- not run: REASON -->' above the block")
    env = dict(os.environ, PATH=os.pathsep.join([os.path.dirname(sys.executable),
                                                 os.environ.get("PATH", "")]))
    env.setdefault("HOME", str(tmp_path))
    for command in commands:
        proc = subprocess.run(command, shell=True, cwd=tmp_path, env=env, capture_output=True,
                              text=True, timeout=120)
        assert proc.returncode == 0, (f"{where}: {command!r} exited {proc.returncode}\n"
                                      f"{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
