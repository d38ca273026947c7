"""README.md is a front door: at most 200 lines, the headline result on its first screen, every generated block
filled by its script, nothing specific to one machine; every generated block of docs/ filled too."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
README = REPO / "README.md"
PLACEHOLDER = re.compile(r"<!-- (\w+):begin -->\n\(written by `[^`]+`\)\n<!-- \1:end -->")


def test_readme_is_at_most_200_lines_with_the_result_on_its_first_screen():
    lines = README.read_text().splitlines()
    assert len(lines) <= 200, f"README.md has {len(lines)} lines"
    first_screen = "\n".join(lines[:50])
    assert "<!-- results:begin -->" in first_screen and "## The two commands" in "\n".join(lines[:60])


def test_readme_names_no_machine():
    text = README.read_text()
    for pattern in (r"/root/", r"/home/\w+", r"\.pyenv", r"load average ≈", r"on this \d-core machine"):
        assert not re.search(pattern, text), pattern


def test_every_generated_block_is_filled():
    empty = []
    for path in [README, *sorted((REPO / "docs").glob("*.md")), *sorted(REPO.glob("*/README.md"))]:
        empty += [f"{path.relative_to(REPO)}: {m.group(1)}" for m in PLACEHOLDER.finditer(path.read_text())]
    assert not empty, empty
