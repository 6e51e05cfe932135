"""The command line, in-process through `main(argv)`: every command on every example, exit codes."""

from __future__ import annotations

import json

import pytest

from rmc.compiler import cli
from rmc.compiler.cli import main
from rmc.compiler.frontend.driver import compile_spec
from rmc.compiler.frontend.sources import read_source
from conftest import EXAMPLES, REPO

# Relative to the repository root, so that file names in outputs are the same on every checkout.
MISSIONS = sorted(p.relative_to(REPO) for p in EXAMPLES.glob("*/*.rml"))
MAPS = sorted(p.relative_to(REPO) for p in EXAMPLES.glob("*/*.rmap"))


@pytest.fixture(autouse=True)
def at_repository_root(monkeypatch):
    monkeypatch.chdir(REPO)


def run(capsys, *argv):
    code = main(list(map(str, argv)))
    out, err = capsys.readouterr()
    return code, out, err


def test_examples_exist():
    assert [p.parent.name for p in MISSIONS] == ["example1", "garbage_collection", "quadrotors", "ring5"]


@pytest.mark.parametrize("mission", MISSIONS, ids=lambda p: p.stem)
def test_check_summary(capsys, mission):
    code, out, err = run(capsys, "check", mission, "--no-revision")
    assert code == 0, err
    assert "Robots" in out and "Adjacency" in out and "Variables" in out and "encode-motion" in out


@pytest.mark.parametrize("mission", MISSIONS, ids=lambda p: p.stem)
def test_check_json(capsys, golden, mission):
    # revision is covered by test_revise.py; here the summary before it
    code, out, err = run(capsys, "check", mission, "--json", "--no-revision")
    assert code == 0, err
    summary = json.loads(out)
    assert summary["mission"] == mission.stem
    assert summary["passes"] == ["encode-motion", "add-deadlock-memory"]
    assert set(summary["formulas"]) == {"env_init", "env_safety", "env_liveness",
                                        "sys_init", "sys_safety", "sys_liveness"}
    assert summary["propositions"]["env"] > 0 and summary["propositions"]["sys"] > 0
    # timing and BDD sizes vary between runs and solver versions: checked for shape, not golden
    assert summary.pop("seconds") >= 0
    assert summary.pop("bdd_nodes_peak") > 0
    golden.check(f"cli/{mission.stem}.check.json", json.dumps(summary, indent=2, sort_keys=True) + "\n")


@pytest.mark.parametrize("rmap", MAPS, ids=lambda p: p.stem)
def test_check_map(capsys, rmap):
    code, out, err = run(capsys, "check", rmap, "--json")
    assert code == 0, err
    assert json.loads(out)["regions"]


@pytest.mark.parametrize("fmt", ["ltl", "slugsin", "json"])
@pytest.mark.parametrize("mission", MISSIONS, ids=lambda p: p.stem)
def test_export(capsys, golden, tmp_path, mission, fmt):
    code, out, err = run(capsys, "export", mission, "--format", fmt)
    assert code == 0, err
    golden.check(f"export/{mission.stem}.{fmt}", out)
    target = tmp_path / f"spec.{fmt}"
    code, _, err = run(capsys, "export", mission, "--format", fmt, "-o", target)
    assert code == 0, err
    assert target.read_text() == out


@pytest.mark.parametrize("fmt", ["ltl", "slugsin", "json"])
def test_export_converts_spec_files(capsys, tmp_path, fmt):
    """Re-exporting an exported spec gives the same spec (provenance aside, which equality ignores)."""
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    first = tmp_path / "a" / f"example1.{fmt}"
    second = tmp_path / "b" / f"example1.{fmt}"
    assert run(capsys, "export", MISSIONS[0], "--format", fmt, "-o", first)[0] == 0
    code, _, err = run(capsys, "export", first, "--format", fmt, "-o", second)
    assert code == 0, err
    read = cli._spec_reader(f".{fmt}")
    again = read(read_source(second, what="spec"))
    assert again == read(read_source(first, what="spec"))
    if fmt != "slugsin":  # slugsin carries only the bits, not the enumerations
        assert again == compile_spec(MISSIONS[0]).spec


def test_examples_are_canonically_formatted(capsys):
    code, _, err = run(capsys, "fmt", "--check", *MISSIONS, *MAPS)
    assert code == 0, err


def test_fmt_write_and_check(capsys, tmp_path):
    path = tmp_path / "m.rmap"
    path.write_text("map   m\nregion a box (0,0)   (1,1)   # room\n\n\n\nregion b box (1,0) (2,1)\n")
    assert run(capsys, "fmt", "--check", path)[0] == 1
    assert run(capsys, "fmt", "--write", path)[0] == 0
    assert run(capsys, "fmt", "--check", path)[0] == 0
    code, out, _ = run(capsys, "fmt", path)
    assert code == 0 and out == path.read_text()


@pytest.mark.parametrize("argv", [["--help"], ["check", "--help"], ["export", "--help"], ["fmt", "--help"]])
def test_help_everywhere(capsys, argv):
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "usage: rmc" in out


def test_version(capsys):
    code, out, _ = run(capsys, "--version")
    assert code == 0 and out.startswith("rmc ")


@pytest.mark.parametrize("argv", [[], ["frobnicate"], ["check"], ["export", "x.rml"],
                                  ["export", "x.rml", "--format", "pdf"]])
def test_usage_errors_exit_1(capsys, argv):
    assert run(capsys, *argv)[0] == 1


def test_user_error_exit_1_with_location(capsys, tmp_path):
    (tmp_path / "m.rmap").write_text("map m\nregion kitchen box (0, 0) (1, 1)\n")
    mission = tmp_path / "m.rml"
    mission.write_text('mission m\nuse map "m.rmap"\nrobot r is a holonomic starting in kitchen\n'
                       "r patrols kitchn\n")
    code, out, err = run(capsys, "check", mission)
    assert code == 1
    assert f"{mission}:4:11" in err and "did you mean `kitchen`?" in err and "Traceback" not in err


def test_missing_file_exit_1(capsys, tmp_path):
    code, _, err = run(capsys, "check", tmp_path / "none.rml")
    assert code == 1 and "does not exist" in err


def test_unknown_extension_exit_1(capsys, tmp_path):
    path = tmp_path / "spec.txt"
    path.write_text("")
    code, _, err = run(capsys, "export", path, "--format", "ltl")
    assert code == 1 and "E0504" in err


def test_internal_error_exit_2(capsys, monkeypatch):
    def broken(args):
        raise RuntimeError("boom")

    monkeypatch.setattr(cli, "_cmd_check", broken)
    code, _, err = run(capsys, "check", MISSIONS[0])
    assert code == 2
    assert "internal error" in err and "bug in rmc" in err and "boom" in err and "Traceback" not in err


def test_compile_extracts_the_strategy_from_the_revision_s_own_game(capsys, tmp_path, monkeypatch):
    """The strategy `rmc compile` packages comes from the revision's last solve, in its own game: no
    fresh solve of the revised spec (`synthesize`), one extraction (`conclude` with a strategy)."""
    from rmc.compiler import synth

    fresh, concluded = [], []
    original_synthesize, original_conclude = synth.synthesize, synth.conclude

    def counted_synthesize(spec, **options):
        fresh.append(options.get("strategy", False))
        return original_synthesize(spec, **options)

    def counted_conclude(game, solution, **options):
        concluded.append(options.get("strategy", False))
        return original_conclude(game, solution, **options)

    monkeypatch.setattr(synth, "synthesize", counted_synthesize)
    monkeypatch.setattr(synth, "conclude", counted_conclude)
    code, out, _err = run(capsys, "compile", "examples/ring5/ring5.rml", "-o", str(tmp_path), "--json")
    summary = json.loads(out)
    assert code == 0 and summary["strategy_checked"] and summary["revisions"]
    assert fresh == [] and concluded == [True]
