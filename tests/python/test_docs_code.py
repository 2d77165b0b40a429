"""The README's and the docs' Python code blocks run as written (doctests of the Markdown).

Each file's ```python blocks run in order in one fresh interpreter, as a reader pastes them, from
an empty folder. A block right after a line ``<!-- not run: REASON -->`` is skipped (the reason
names the test that covers it instead); such a reason must name a test file that exists.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SKIP = re.compile(r"<!--\s*not run:\s*(.+?)\s*-->")
BLOCK = re.compile(r"^```python\n(.*?)^```$", re.S | re.M)


def blocks(page: Path) -> tuple[list[str], list[str]]:
    """``(blocks to run, reasons of the skipped ones)`` of a Markdown page."""
    text = page.read_text(encoding="utf-8")
    run, skipped = [], []
    for m in BLOCK.finditer(text):
        before = text[: m.start()].rstrip().splitlines()[-1:] or [""]
        reason = SKIP.search(before[0])
        (skipped if reason else run).append(reason.group(1) if reason else m.group(1))
    return run, skipped


PAGES_WITH_CODE = [p for p in PAGES if any(blocks(p))]


def test_pages_have_code():
    assert ROOT / "README.md" in PAGES_WITH_CODE and len(PAGES_WITH_CODE) >= 2


@pytest.mark.parametrize("page", PAGES_WITH_CODE, ids=lambda p: p.name)
def test_code_blocks_run(page, tmp_path):
    run, skipped = blocks(page)
    for reason in skipped:
        named = re.findall(r"tests/\S+?\.py", reason)
        assert named and all((ROOT / n).is_file() for n in named), (page.name, reason)
    if not run:
        return
    script = tmp_path / f"{page.stem}.py"
    script.write_text("\n\n".join(run), encoding="utf-8")
    env = {**os.environ, "HALFCAR_GYM_SMOKE": "1", "MPLBACKEND": "Agg"}
    done = subprocess.run(
        [sys.executable, "-W", "error::DeprecationWarning", str(script)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    tail = f"{done.stdout[-2000:]}\n{done.stderr[-4000:]}"
    assert done.returncode == 0, f"{page.name}'s code blocks failed:\n{tail}"
