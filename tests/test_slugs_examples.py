"""Missions exported to .slugsin and solved by slugs (skipped unless SLUGS names the binary).

These check the meaning of the whole front end against the reference synthesizer: the motion
encoding must make swaps impossible on a line and possible around a loop.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from rmc.compiler.driver import compile_spec
from rmc.compiler.printers import FORMATS
from conftest import EXAMPLES

SLUGS = os.environ.get("SLUGS")
pytestmark = pytest.mark.skipif(not SLUGS or not Path(SLUGS).is_file(),
                                reason="set SLUGS=/path/to/slugs to run slugs differential tests")

LINE = "map line\nregion a box (0, 0) (1, 1)\nregion b box (1, 0) (2, 1)\nregion c box (2, 0) (3, 1)\n"
LOOP = LINE + "region d box (0, 1) (3, 2)\n"   # d touches a, b and c from above


def slugs_realizable(spec, *options: str) -> bool:
    path_text = FORMATS["slugsin"](spec)
    result = subprocess.run([SLUGS, *options, "/dev/stdin"], input=path_text, capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    if "RESULT: Specification is realizable." in result.stderr:
        return True
    assert "RESULT: Specification is unrealizable." in result.stderr, result.stderr
    return False


@pytest.mark.parametrize("mission", sorted(EXAMPLES.glob("*/*.rml")), ids=lambda p: p.stem)
@pytest.mark.parametrize("options", [(), ("--sysInitRoboticsSemantics",)], ids=["default", "robotics"])
def test_examples_are_realizable(mission, options):
    assert slugs_realizable(compile_spec(mission).spec, *options)


TWO = ("mission t\nuse map \"m.rmap\"\nrobot r1 is a holonomic starting in a\n"
       "robot r2 is a holonomic starting in c\n")

CASES = [
    ("one robot patrols the ends of a line", LINE, TWO + "r1 patrols a and c\n", True),
    ("the middle of the line is forbidden", LINE, TWO + "r1 patrols a and c\nnever r1 is in b\n", False),
    ("avoiding the middle of the line", LINE, TWO + "r1 patrols a and c\nr1 avoids b\n", False),
    ("two robots cannot swap on a line", LINE,
     TWO + "r1 patrols c\nr2 patrols a\nalways not (r1 is in b and r2 is in b)\n"
           "always not (r1 is in a and r2 is in a)\nalways not (r1 is in c and r2 is in c)\n", False),
    ("two robots swap around a loop", LOOP,
     TWO + "r1 patrols c\nr2 patrols a\nalways not (r1 is in b and r2 is in b)\n"
           "always not (r1 is in a and r2 is in a)\nalways not (r1 is in c and r2 is in c)\n"
           "always not (r1 is in d and r2 is in d)\n", True),
    ("a goal that depends on a sensor", LINE,
     TWO + "sensor alarm\nif alarm then r1 goes to c\nr1 patrols a\n", True),
    ("a sensor that forbids the goal forever", LINE,
     TWO + "sensor alarm\nr1 patrols c\nif r1 sensed alarm then r1 stays there\n", False),
    ("... unless the sensor is assumed to turn off", LINE,
     TWO + "sensor alarm\nr1 patrols c\nif alarm then r1 stays there\nassume infinitely often not alarm\n",
     True),
]


@pytest.mark.parametrize("name, rmap, mission, expected", CASES, ids=[c[0] for c in CASES])
def test_meaning_against_slugs(tmp_path, name, rmap, mission, expected):
    (tmp_path / "m.rmap").write_text(rmap)
    (tmp_path / "t.rml").write_text(mission)
    spec = compile_spec(tmp_path / "t.rml").spec
    assert slugs_realizable(spec) is expected
