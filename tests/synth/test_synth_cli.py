"""The `rmc synth` contract (used by scripts) and strategy export, in-process through `main(argv)`."""

from __future__ import annotations

import json

import pytest

from rmc.compiler.cli import main
from rmc.compiler.frontend.parser.slugsin import read_slugsin_file
from rmc.compiler.synth import export
from rmc.compiler.synth.check import check
from conftest import EXAMPLES

REALIZABLE = """\
[INPUT]
req
[OUTPUT]
grant
[SYS_TRANS]
| ! req' grant'
[ENV_LIVENESS]
req
[SYS_LIVENESS]
grant
"""

UNREALIZABLE = REALIZABLE.replace("[SYS_TRANS]\n| ! req' grant'\n", "[SYS_TRANS]\n| ! req' ! grant'\n")


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def files(tmp_path):
    (tmp_path / "yes.slugsin").write_text(REALIZABLE)
    (tmp_path / "no.slugsin").write_text(UNREALIZABLE)
    (tmp_path / "no.txt").write_text(UNREALIZABLE)
    return tmp_path


def test_result_lines(capsys, files):
    assert run(capsys, "synth", files / "yes.slugsin")[:2] == (0, "RESULT: realizable\n")
    assert run(capsys, "synth", files / "no.slugsin")[:2] == (0, "RESULT: unrealizable\n")
    assert run(capsys, "synth", files / "no.txt", "--robotics-init")[:2] == (0, "RESULT: unrealizable\n")


def test_json_fields(capsys, files):
    code, out, _ = run(capsys, "synth", files / "yes.slugsin", "--json", "--strategy", files / "s.json")
    data = json.loads(out)
    assert code == 0 and data["realizable"] is True and data["strategy_checked"] is True
    assert isinstance(data["seconds"], float) and data["bdd_nodes_peak"] > 0 and data["strategy_states"] > 0
    code, out, _ = run(capsys, "synth", files / "no.slugsin", "--json", "--counterstrategy")
    data = json.loads(out)
    assert data["realizable"] is False and data["counterstrategy_states"] > 0 and data["counterstrategy_checked"]


@pytest.mark.parametrize("suffix", [".json", ".dot", ".aut"])
def test_strategy_files(capsys, files, suffix):
    target = files / f"out{suffix}"
    assert run(capsys, "synth", files / "yes.slugsin", "--strategy", target)[0] == 0
    text = target.read_text()
    if suffix == ".json":
        machine = export.from_json(text, read_slugsin_file(files / "yes.slugsin"))
        assert check(machine).ok
        assert export.to_json(machine) == text
    elif suffix == ".dot":
        assert text.startswith("digraph") and "->" in text
    else:
        assert text.startswith("State 0 with rank 0 -> <req:") and "With successors" in text


def test_counterstrategy_file_in_slugs_format(capsys, files):
    target = files / "counter.aut"
    assert run(capsys, "synth", files / "no.slugsin", "--counterstrategy", "--strategy", target)[0] == 0
    assert target.read_text().startswith("State 0 with rank (")


def test_unrealizable_without_counterstrategy_says_why(capsys, files):
    code, out, err = run(capsys, "synth", files / "no.slugsin", "--strategy", files / "x.json")
    assert code == 0 and out == "RESULT: unrealizable\n" and "--counterstrategy" in err
    assert not (files / "x.json").exists()


def test_bad_input_exit_1(capsys, files):
    (files / "bad.slugsin").write_text("[INPUT]\na\n[SYS_TRANS]\n& a\n")
    code, _, err = run(capsys, "synth", files / "bad.slugsin")
    assert code == 1 and "E0711" in err


# Before revision (Algorithm 1) only example1 is realizable: its robots can always go around each
# other, while dynamic obstacles can trap a robot in the dead ends of the other two maps.
REALIZABLE_BEFORE_REVISION = {"example1": True, "garbage_collection": False, "quadrotors": False, "ring5": False}


@pytest.mark.parametrize("mission", sorted(EXAMPLES.glob("*/*.rml")), ids=lambda p: p.stem)
def test_missions_synthesize_with_checked_machines(capsys, mission, tmp_path):
    code, out, err = run(capsys, "synth", mission, "--json", "--strategy", tmp_path / "s.json",
                         "--counterstrategy")
    assert code == 0, err
    data = json.loads(out)
    expected = REALIZABLE_BEFORE_REVISION[mission.stem]
    assert data["realizable"] is expected
    assert data["strategy_checked" if expected else "counterstrategy_checked"] is True


def test_check_reports_realizability(capsys):
    code, out, err = run(capsys, "check", EXAMPLES / "example1" / "example1.rml", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["realizable"] is True and data["seconds"] >= 0 and data["bdd_nodes_peak"] > 0


def test_machine_beyond_the_limit_is_a_diagnostic(capsys, files):
    code, out, err = run(capsys, "synth", files / "yes.slugsin", "--strategy", files / "s.json",
                         "--max-states", "1")
    assert code == 1 and "E0803" in err and "--max-states" in err and "Traceback" not in err
    assert not (files / "s.json").exists()
    code, _, err = run(capsys, "synth", files / "no.slugsin", "--counterstrategy", "--max-states", "1")
    assert code == 1 and "E0803" in err and "counterstrategy" in err


def test_machine_on_stdout_moves_the_verdict_to_stderr(capsys, files):
    code, out, err = run(capsys, "synth", files / "yes.slugsin", "--strategy", "-", "--json")
    assert code == 0 and out.startswith("State 0 with rank 0")
    assert json.loads(err.strip().splitlines()[-1])["realizable"] is True
