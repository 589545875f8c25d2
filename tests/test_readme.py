"""The README's "write your own scene" works as written: its heredoc is a valid scene file and
the command after it plans a verified route on it."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

from flypath import formats
from flypath.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"


def _own_scene_block() -> tuple[str, str, list[str]]:
    text = README.read_text(encoding="utf-8")
    section = text[text.index("### Write your own scene"):]
    m = re.search(r"cat > (\S+) <<'EOF'\n(.*?)\nEOF\n(flypath [^\n]+)\n", section, re.S)
    assert m is not None, "the README's own-scene example is gone"
    return m.group(1), m.group(2), shlex.split(m.group(3))


def test_readme_own_scene_plans_as_written(tmp_path, monkeypatch, capsys):
    name, body, command = _own_scene_block()
    monkeypatch.chdir(tmp_path)
    (tmp_path / name).write_text(body + "\n")
    assert formats.violation("scenario", json.loads(body)) is None
    assert command[1] == "plan" and name in command
    assert main(command[1:]) == 0
    out = capsys.readouterr().out
    assert out.startswith("route found: my-yard") and "collision-free" in out
    route = json.loads((tmp_path / "my_route.json").read_text())
    assert route["verification"]["min_clearance_m"] >= 2.0  # the scene's margin, kept
    assert route["verification"]["min_zone_clearance_m"] >= 2.0
    assert (tmp_path / "my_route.png").stat().st_size > 10_000
