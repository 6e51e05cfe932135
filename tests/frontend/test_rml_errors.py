"""Every error case that RML.md promises, end to end through `rmc check`: file:line:col, caret, help.

Errors exit with 1, warnings with 0; no case may print a traceback.
"""

from __future__ import annotations

import re

import pytest

from rmc.compiler.cli import main

MAP = """\
map house
region bedroom box (0, 0) (4, 4)
region hall box (4, 0) (6, 4)
region kitchen box (6, 0) (10, 4)
obstacle sofa box (1, 1) (2, 2)
"""

MISSION = """\
mission m
use map "house.rmap"
robot nao1 is a humanoid starting in bedroom
sensor garbage for nao1
action pickup for nao1
"""

# (case, map text, mission text, severity, code, "line:col" of the caret)
CASES = [
    ("unknown region", MAP, MISSION + "nao1 patrols kitchn\n", "error", "E0102", "m.rml:6:14"),
    ("unknown robot", MAP, MISSION + "nao3 patrols kitchen\n", "error", "E0101", "m.rml:6:1"),
    ("unknown sensor", MAP, MISSION + "if nao1 senses garbge then nao1 does pickup\n", "error", "E0103",
     "m.rml:6:16"),
    ("unknown action", MAP, MISSION + "if nao1 senses garbage then nao1 does pickp\n", "error", "E0104",
     "m.rml:6:39"),
    ("unknown model", MAP, MISSION.replace("a humanoid", "a humanoyd"), "error", "E0105", "m.rml:3:17"),
    ("unknown sentence", MAP, MISSION + "nao1 wanders around\n", "error", "E0001", "m.rml:6:6"),
    ("formula outside GR(1)", MAP, MISSION + "ltl sys liveness: []<>([](nao1 in hall))\n", "error", "E0201",
     "m.rml:6:24"),
    ("overlapping regions", MAP + "region closet box (3, 3) (5, 5)\n", MISSION, "error", "E0301",
     "house.rmap:6:8"),
    ("disconnected regions", MAP + "region shed box (20, 20) (21, 21)\n", MISSION + "nao1 patrols hall\n",
     "warning", "W0312", "house.rmap:6:8"),
    ("unreachable goal", MAP + "region shed box (20, 20) (21, 21)\n", MISSION + "nao1 patrols shed\n",
     "warning", "W0405", "m.rml:6:1"),
    ("start region is an obstacle", MAP, MISSION.replace("starting in bedroom", "starting in sofa"),
     "error", "E0401", "m.rml:3:38"),
    ("start region outside the map", MAP, MISSION.replace("starting in bedroom", "starting in garden"),
     "error", "E0401", "m.rml:3:38"),
    ("missing map file", None, MISSION, "error", "E0501", "m.rml:2:1"),
    ("unreadable map file", b"map house\n\xff\xfe region\n", MISSION, "error", "E0501", "house.rmap:2:1"),
    ("mixing environment and system", MAP, MISSION + "assume always nao1 is doing pickup\n", "error",
     "E0601", "m.rml:6:1"),
]


@pytest.mark.parametrize("case, rmap, mission, severity, code, where", CASES, ids=[c[0] for c in CASES])
def test_rml_error_case(tmp_path, monkeypatch, capsys, case, rmap, mission, severity, code, where):
    monkeypatch.chdir(tmp_path)
    if isinstance(rmap, bytes):
        (tmp_path / "house.rmap").write_bytes(rmap)
    elif rmap is not None:
        (tmp_path / "house.rmap").write_text(rmap)
    (tmp_path / "m.rml").write_text(mission)
    exit_code = main(["check", "m.rml"])
    _, err = capsys.readouterr()
    assert exit_code == (1 if severity == "error" else 0), err
    assert f"{severity}[{code}]" in err, err
    block = err[err.index(f"{severity}[{code}]"):]
    assert f"--> {where}\n" in block, block
    assert re.search(r"\n\s*\d+ \| .*\n\s*\| *\^+", block), "a caret under the source line"
    assert "= help:" in block.split("\n\n")[0], "a hint"
    assert "Traceback" not in err
