"""The meaning of the front end, decided by a synthesizer: crafted missions and the bundled examples.

Every case runs through rmc's own solver in every test run, and through slugs as well when SLUGS
names its binary (the reference synthesizer, on the exported .slugsin). The crafted missions are about
the motion encoding and the sentences, so they are lowered without deadlock inputs (as
`--no-deadlock-resolution`): a swap must be impossible on a line and possible around a loop. The
examples are about the whole chain: each is realizable after its revision, and unrealizable before it
where its robots can block each other on the way to a goal. Each case names a wrong encoding it would catch, and
`test_each_case_catches_a_wrong_encoding` applies it and sees the verdict flip.
"""

from __future__ import annotations

import os
import subprocess
from dataclasses import replace
from pathlib import Path

import pytest

from rmc.compiler.frontend.driver import compile_spec
from rmc.compiler.ir import SYS, Motion
from rmc.compiler.frontend.lower import LowerOptions
from rmc.compiler.passes.encode_motion import EncodeMotion
from rmc.compiler.printers import FORMATS
from rmc.compiler.revision.revise import revise
from rmc.compiler.synth import synthesize
from conftest import EXAMPLES

SLUGS = os.environ.get("SLUGS")
SOLVERS = ["rmc", pytest.param("slugs", marks=pytest.mark.skipif(
    not SLUGS or not Path(SLUGS).is_file(), reason="set SLUGS=/path/to/slugs to run slugs as well"))]
WITHOUT_DEADLOCK = LowerOptions(deadlock_resolution=False)

LINE = "map line\nregion a box (0, 0) (1, 1)\nregion b box (1, 0) (2, 1)\nregion c box (2, 0) (3, 1)\n"
LOOP = LINE + "region d box (0, 1) (3, 2)\n"   # d touches a, b and c from above


def realizable(spec, solver: str, robotics: bool = False) -> bool:
    """The verdict of rmc's solver or of slugs (default or robotics initial semantics)."""
    if solver == "rmc":
        return synthesize(spec, robotics_init=robotics).realizable
    options = ["--sysInitRoboticsSemantics"] if robotics else []
    result = subprocess.run([SLUGS, *options, "/dev/stdin"], input=FORMATS["slugsin"](spec),
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    if "RESULT: Specification is realizable." in result.stderr:
        return True
    assert "RESULT: Specification is unrealizable." in result.stderr, result.stderr
    return False


# ----------------------------------------------------------------------- wrong encodings to catch

def everything_adjacent(monkeypatch):
    """Motion: every region reachable from every other in one step."""
    monkeypatch.setattr(Motion, "adj", lambda self, region: self.regions)


def motions_never_complete(monkeypatch):
    """Motion: no environment liveness ψg, so the environment may hold a robot where it is forever."""
    apply = EncodeMotion.apply

    def without_completion(self, spec):
        return replace(apply(self, spec), env_liveness=spec.env_liveness)

    monkeypatch.setattr(EncodeMotion, "apply", without_completion)


def sensors_owned_by_the_system(spec):
    """Lowering: a sensor becomes a variable the robots choose."""
    robots = {v for r in spec.motion.robots for v in (r.region, r.target)}
    return replace(spec, variables=tuple(
        replace(v, owner=SYS) if v.is_bool and v.owner != SYS and v.name not in robots
        and v.name not in spec.motion.deadlock_inputs else v for v in spec.variables))


def assumptions_dropped(spec):
    """Lowering: the user's `assume` sentences are lost."""
    return replace(spec, env_liveness=tuple(f for f in spec.env_liveness if f.provenance.origin != "lower"))


TWO = ("mission t\nuse map \"m.rmap\"\nrobot r1 is a holonomic starting in a\n"
       "robot r2 is a holonomic starting in c\n")
SWAP = "r1 patrols c\nr2 patrols a\n" + "".join(
    f"always not (r1 is in {x} and r2 is in {x})\n" for x in "abc")

# name, map, mission, realizable, the wrong encoding it catches (a monkeypatch of the front end,
# or a function of the spec after the pipeline)
CASES = [
    ("one robot patrols the ends of a line", LINE, TWO + "r1 patrols a and c\n", True,
     motions_never_complete),
    ("the middle of the line is forbidden", LINE, TWO + "r1 patrols a and c\nnever r1 is in b\n", False,
     everything_adjacent),
    ("avoiding the middle of the line", LINE, TWO + "r1 patrols a and c\nr1 avoids b\n", False,
     everything_adjacent),
    ("two robots cannot swap on a line", LINE, TWO + SWAP, False, everything_adjacent),
    ("two robots swap around a loop", LOOP, TWO + SWAP + "always not (r1 is in d and r2 is in d)\n", True,
     motions_never_complete),
    ("a goal that depends on a sensor", LINE, TWO + "sensor alarm\nif alarm then r1 goes to c\nr1 patrols a\n",
     True, motions_never_complete),
    ("a sensor that forbids the goal forever", LINE,
     TWO + "sensor alarm\nr1 patrols c\nif r1 sensed alarm then r1 stays there\n", False,
     sensors_owned_by_the_system),
    ("... unless the sensor is assumed to turn off", LINE,
     TWO + "sensor alarm\nr1 patrols c\nif alarm then r1 stays there\nassume infinitely often not alarm\n",
     True, assumptions_dropped),
]
IDS = [c[0] for c in CASES]


def crafted(tmp_path, rmap: str, mission: str):
    (tmp_path / "m.rmap").write_text(rmap)
    (tmp_path / "t.rml").write_text(mission)
    return compile_spec(tmp_path / "t.rml", WITHOUT_DEADLOCK).spec


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("name, rmap, mission, expected, wrong", CASES, ids=IDS)
def test_meaning(tmp_path, solver, name, rmap, mission, expected, wrong):
    assert realizable(crafted(tmp_path, rmap, mission), solver) is expected


@pytest.mark.parametrize("name, rmap, mission, expected, wrong", CASES, ids=IDS)
def test_each_case_catches_a_wrong_encoding(tmp_path, monkeypatch, name, rmap, mission, expected, wrong):
    if wrong in (everything_adjacent, motions_never_complete):
        wrong(monkeypatch)
        spec = crafted(tmp_path, rmap, mission)
    else:
        spec = wrong(crafted(tmp_path, rmap, mission))
    assert realizable(spec, "rmc") is not expected, f"{wrong.__name__} goes unnoticed"


EXAMPLE_FILES = sorted(EXAMPLES.glob("*/*.rml"))
# whether each example is realizable before its revision: in example1 no robot ever needs to pass
# another, in the others a blocked robot can be kept from its goal
REALIZABLE_BEFORE = {"example1": True, "garbage_collection": False, "quadrotors": False, "ring5": False}


def test_every_example_has_its_expected_verdict():
    assert sorted(p.stem for p in EXAMPLE_FILES) == sorted(REALIZABLE_BEFORE)


@pytest.mark.slow
@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("robotics", [False, True], ids=["default", "robotics"])
@pytest.mark.parametrize("mission", EXAMPLE_FILES, ids=lambda p: p.stem)
def test_examples_are_realizable_after_their_revision(mission, robotics, solver):
    spec = compile_spec(mission).spec
    before = REALIZABLE_BEFORE[mission.stem]
    assert realizable(spec, solver, robotics) is before
    revised = revise(spec, robotics_init=robotics)
    assert revised.realizable and bool(revised.assumptions) is not before
    assert realizable(revised.spec, solver, robotics)


@pytest.mark.slow
def test_the_examples_catch_motions_that_never_complete(monkeypatch):
    """With the environment free to hold a robot forever, no revision of deadlock assumptions can make
    the garbage mission realizable."""
    motions_never_complete(monkeypatch)
    spec = compile_spec(EXAMPLES / "garbage_collection" / "garbage_collection.rml").spec
    assert not revise(spec).realizable
