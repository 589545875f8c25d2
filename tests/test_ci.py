"""CI runs what the README says: the last line of ``.ci/run`` is the README's test command (the
second command of its Set-up section), and that command lints, type-checks and runs the suite."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _setup_commands() -> list[str]:
    readme = ROOT.joinpath("README.md").read_text(encoding="utf-8")
    section = readme.split("\n## Set-up", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```bash\n(.*?)```", section, re.S)
    assert block, "no bash block in the README's Set-up section"
    return [line for line in block.group(1).splitlines() if line.strip()]


def test_ci_runs_the_readme_test_command():
    script = ROOT.joinpath(".ci", "run").read_text(encoding="utf-8").strip().splitlines()
    assert script[-1] == _setup_commands()[1]


def test_the_test_command_lints_type_checks_and_tests():
    steps = [s.strip() for s in _setup_commands()[1].split("&&")]
    assert steps[-3:] == ["ruff check src tests benchmarks", "mypy", "python -m pytest"]
