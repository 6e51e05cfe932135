"""Hostile inputs to the front end, through `main(argv)`: each is refused with a located diagnostic and
exit code 1 (or read, for deep formulas that rmc can handle), never an internal error or a traceback.

The cost cases are sized so that the old quadratic behaviour would take minutes (8,000 lines with an
open parenthesis each took over two minutes), and where there is a natural unit of work they count it:
pairwise shape tests of a map, specs built while lowering.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from rmc.compiler import ir
from rmc.compiler.cli import main
from rmc.compiler.frontend import maps
from rmc.compiler.frontend.parser.limits import (MAX_NAME, MAX_NUMBER, MAX_POINTS, MAX_REGIONS, MAX_ROBOTS,
                                                 MAX_SENSORS)

STRIP = """map strip
region a box (0, 0) (4, 4)
region b box (4, 0) (8, 4)
region c box (8, 0) (12, 4)
region d box (12, 0) (16, 4)
"""
HEAD = 'mission m\nuse map "strip.rmap"\n'


def run(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "E9999" not in err, err
    return code, out, err


def refused(capsys, code: str, *argv) -> str:
    """Runs the command line; asserts exit 1 with `code` at a file:line:col; returns stderr."""
    status, _, err = run(capsys, *argv)
    assert status == 1, err
    assert f"error[{code}]" in err, err
    assert re.search(rf"error\[{code}\][^\n]*\n\s*--> [^\n]+:\d+:\d+", err), err
    return err


def mission(tmp_path: Path, body: str, rmap: str = STRIP) -> Path:
    (tmp_path / "strip.rmap").write_text(rmap)
    path = tmp_path / "m.rml"
    path.write_text(HEAD + body)
    return path


# ------------------------------------------------------------------------------------ cost

def test_many_unclosed_parentheses_are_reported_in_linear_time(capsys, tmp_path):
    lines = 8_000
    path = mission(tmp_path, "robot r is a holonomic starting in a\n"
                   + "always (r is in a and not r is in b\n" * lines)
    err = refused(capsys, "E0004", "check", path)
    assert f"aborting due to {lines:,} previous errors" in err or f"due to {lines} previous errors" in err


def test_one_unclosed_parenthesis_keeps_the_rest_of_the_file_checked(capsys, tmp_path):
    path = mission(tmp_path, "robot r is a holonomic starting in a\nalways (r is in a\n"
                   + "r patrols a and b\n" * 4_000 + "r flies to a\n")
    err = refused(capsys, "E0004", "check", path)
    assert "error[E0001]: unknown sentence" in err and "m.rml:4005:" in err


def test_lowering_builds_no_spec_per_formula(capsys, tmp_path, monkeypatch):
    # The old lowering checked each formula against a new Spec of all variables: quadratic in robots.
    built = []
    post_init = ir.Spec.__post_init__
    monkeypatch.setattr(ir.Spec, "__post_init__", lambda self: (built.append(1), post_init(self))[1])
    robots = MAX_ROBOTS
    body = "".join(f"robot r{i} is a holonomic starting in {'abcd'[i % 4]}\n" for i in range(robots))
    body += "".join(f"r{i} patrols {'abcd'[i % 4]} and {'abcd'[(i + 2) % 4]}\n" for i in range(robots))
    path = mission(tmp_path, body + "r0 patrols nowhere\n")
    refused(capsys, "E0102", "check", path)
    assert len(built) <= 2, len(built)


def test_map_tests_only_pairs_of_nearby_regions(capsys, tmp_path, monkeypatch):
    calls = {"overlap": 0, "shared": 0}
    overlap, shared = maps.geo.interior_overlap, maps.geo.shared_boundary

    def counted(name, f):
        def g(*args, **kwargs):
            calls[name] += 1
            return f(*args, **kwargs)
        return g

    monkeypatch.setattr(maps.geo, "interior_overlap", counted("overlap", overlap))
    monkeypatch.setattr(maps.geo, "shared_boundary", counted("shared", shared))
    n, side = 1_000, 32
    lines = ["map grid"] + [f"region g{k} box ({k % side}, {k // side}) ({k % side + 1}, {k // side + 1})"
                            for k in range(n)]
    lines.append("region extra box (0.5, 0.5) (1.5, 1.5)")      # overlaps four of them
    (tmp_path / "grid.rmap").write_text("\n".join(lines) + "\n")
    err = refused(capsys, "E0301", "check", tmp_path / "grid.rmap")
    assert err.count("error[E0301]") == 4
    # each square meets its 8 neighbours: about 4 n pairs, not n² / 2
    assert calls["overlap"] < 10 * n and calls["shared"] < 10 * n, calls


# ---------------------------------------------------------------------------------- limits

def test_a_huge_name_is_refused_before_parsing(capsys, tmp_path):
    path = mission(tmp_path, "robot r is a holonomic starting in a\nr patrols " + "x" * 1_000_000 + "\n")
    err = refused(capsys, "E0006", "check", path)
    assert f"names have at most {MAX_NAME} characters" in err


def test_a_huge_name_in_a_map_is_refused(capsys, tmp_path):
    (tmp_path / "m.rmap").write_text("map m\nregion " + "r" * 100_000 + " box (0, 0) (1, 1)\n")
    refused(capsys, "E0006", "check", tmp_path / "m.rmap")


def test_a_huge_file_name_is_refused(capsys, tmp_path):
    (tmp_path / "m.rmap").write_text('map m\ndimension 3\nregion a mesh "' + "a/" * 3_000 + 'x.stl"\n')
    refused(capsys, "E0006", "check", tmp_path / "m.rmap")


def test_too_many_robots(capsys, tmp_path):
    names = ", ".join(f"r{i}" for i in range(MAX_ROBOTS + 1))
    err = refused(capsys, "E0006", "check", mission(tmp_path, f"robots {names} are humanoid\n"))
    assert f"r{MAX_ROBOTS} are" in err


def test_too_many_sensors(capsys, tmp_path):
    body = "robot r is a humanoid\n" + "".join(f"sensor s{k}\n" for k in range(MAX_SENSORS + 1))
    refused(capsys, "E0006", "check", mission(tmp_path, body))


def test_too_many_regions(capsys, tmp_path):
    lines = ["map m"] + [f"region g{k} box ({k}, 0) ({k + 1}, 1)" for k in range(MAX_REGIONS + 1)]
    (tmp_path / "m.rmap").write_text("\n".join(lines) + "\n")
    err = refused(capsys, "E0006", "check", tmp_path / "m.rmap")
    assert f"region g{MAX_REGIONS} box" in err


def test_too_many_points(capsys, tmp_path):
    n = MAX_POINTS + 1
    points = " ".join(f"({2 + math.cos(2 * math.pi * k / n):.5f}, {2 + math.sin(2 * math.pi * k / n):.5f})"
                      for k in range(n))
    (tmp_path / "m.rmap").write_text(f"map m\nregion round polygon {points}\n")
    refused(capsys, "E0006", "check", tmp_path / "m.rmap")


def circle(name: str, x: float, y: float, r: float, n: int) -> str:
    points = " ".join(f"({x + r * math.cos(2 * math.pi * i / n):.5f}, {y + r * math.sin(2 * math.pi * i / n):.5f})"
                      for i in range(n))
    return f"region {name} polygon {points}"


def test_a_map_too_detailed_to_check(capsys, tmp_path):
    # six circles of 1,000 points, far apart: each is checked alone, quadratic in its points
    lines = ["map m"] + [circle(f"c{k}", 10 * k, 0, 3, MAX_POINTS) for k in range(6)]
    (tmp_path / "m.rmap").write_text("\n".join(lines) + "\n")
    err = refused(capsys, "E0006", "check", tmp_path / "m.rmap")
    assert "too detailed to check" in err


def test_a_map_too_detailed_to_check_pairwise(capsys, tmp_path):
    # four circles whose bounding boxes meet along a diagonal: each pair compares 900 x 900 points
    lines = ["map m"] + [circle(f"c{k}", 4.5 * k, 4.5 * k, 3, 900) for k in range(4)]
    (tmp_path / "m.rmap").write_text("\n".join(lines) + "\n")
    err = refused(capsys, "E0006", "check", tmp_path / "m.rmap")
    assert "`c0` has 900 points" in err and "5,670,000 pairs of points" in err


def test_a_map_smaller_than_a_millimetre(capsys, tmp_path):
    (tmp_path / "m.rmap").write_text("map m\nregion a box (0, 0) (1e-300, 1e-300)\n")
    refused(capsys, "E0006", "check", tmp_path / "m.rmap")


# --------------------------------------------------------------------------------- numbers

@pytest.mark.parametrize("number", ["1e400", "1" * 5_000, "-1e7", f"{MAX_NUMBER * 2:.0f}"])
def test_a_coordinate_out_of_range(capsys, tmp_path, number):
    (tmp_path / "m.rmap").write_text(f"map m\nregion a box (0, 0) ({number}, 1)\n")
    err = refused(capsys, "E0005", "check", tmp_path / "m.rmap")
    assert "number out of range" in err


def test_a_dimension_of_5000_digits(capsys, tmp_path):
    (tmp_path / "m.rmap").write_text("map m\ndimension " + "2" * 5_000 + "\nregion a box (0, 0) (1, 1)\n")
    refused(capsys, "E0005", "check", tmp_path / "m.rmap")


def test_a_model_parameter_out_of_range(capsys, tmp_path):
    path = mission(tmp_path, "model big is a humanoid with radius 1e400\nrobot r is a big starting in a\n")
    refused(capsys, "E0005", "check", path)


# ----------------------------------------------------------------------------- spec readers

@pytest.mark.parametrize("line", ["$ \u00b2 a a", "$ 2 a ? \u00b9", "$ " + "1" * 5_000 + " a",
                                  "$ 2 a ? " + "1" * 5_000])
def test_slugsin_memory_with_odd_digits(capsys, tmp_path, line):
    (tmp_path / "s.slugsin").write_text(f"[INPUT]\na\n[SYS_TRANS]\n{line}\n")
    refused(capsys, "E0711", "export", tmp_path / "s.slugsin", "--format", "ltl")


@pytest.mark.parametrize("name", ['"\\udc80"', '"\\ud800x"', '"\\x"', '"\\u12"'])
def test_ltl_quoted_name_that_is_not_text(capsys, tmp_path, name):
    (tmp_path / "s.ltl").write_text(f"spec s\ninput {name}\nsys safety:\n  []({name})\n")
    err = refused(capsys, "E0701", "export", tmp_path / "s.ltl", "--format", "json")
    err.encode("utf-8")     # the diagnostic itself is printable


def test_ltl_with_a_surrogate_encoded_in_utf8(capsys, tmp_path):
    (tmp_path / "s.ltl").write_bytes(b"spec s\ninput \xed\xb2\x80\n")
    status, _, err = run(capsys, "export", tmp_path / "s.ltl", "--format", "ltl")
    assert status == 1 and "not UTF-8" in err, err


def json_spec(formula, name="s") -> str:
    return json.dumps({"format": "rmc-spec", "version": 1, "name": name, "passes": [],
                       "variables": [{"name": "a", "owner": "env", "domain": None}],
                       "motion": {"robots": [], "actions": [], "regions": [], "adjacency": []},
                       "env_init": [], "env_safety": [], "env_liveness": [], "sys_init": [], "sys_liveness": [],
                       "sys_safety": [{"formula": formula, "provenance": {"origin": "source", "note": ""}}]})


@pytest.mark.parametrize("case", ["surrogate", "long_integer", "unknown_variable"])
def test_json_reader(capsys, tmp_path, case):
    text = {"surrogate": json_spec(["var", "a"], name="\udc80"),
            "long_integer": json_spec(["var", "a"]).replace('"version": 1', '"version": ' + "1" * 5_000),
            "unknown_variable": json_spec(["var", "b"])}[case]
    (tmp_path / "s.json").write_text(text)
    if case == "unknown_variable":     # a schema error: named by its path in the document
        status, _, err = run(capsys, "synth", tmp_path / "s.json")
        assert status == 1 and "error[E0731]" in err and "sys_safety[0].formula" in err, err
    else:
        refused(capsys, "E0731", "export", tmp_path / "s.json", "--format", "ltl")


# ------------------------------------------------------------------------------ deep nesting

DEPTH = 100_000


def test_deep_parentheses_in_a_mission(capsys, tmp_path):
    path = mission(tmp_path, "robot r is a holonomic starting in a\nalways " + "(" * DEPTH + "r is in a"
                   + ")" * DEPTH + "\n")
    refused(capsys, "E0002", "check", path)


@pytest.mark.parametrize("formula", ["(" * DEPTH + "a" + ")" * DEPTH, "!" * DEPTH + "a"])
def test_deep_ltl_is_read(capsys, tmp_path, formula):
    (tmp_path / "s.ltl").write_text(f"spec s\ninput a\nsys safety:\n  []({formula})\n")
    status, out, err = run(capsys, "export", tmp_path / "s.ltl", "--format", "slugsin")
    assert status == 0, err
    assert "[SYS_TRANS]" in out


def test_deep_slugsin_is_read(capsys, tmp_path):
    (tmp_path / "s.slugsin").write_text("[INPUT]\na\n[SYS_TRANS]\n" + "! " * DEPTH + "a\n")
    status, out, err = run(capsys, "export", tmp_path / "s.slugsin", "--format", "ltl")
    assert status == 0, err


def test_deep_json_is_refused_at_its_place(capsys, tmp_path):
    formula = '["not", ' * DEPTH + '["var", "a"]' + "]" * DEPTH
    (tmp_path / "s.json").write_text(json_spec("HOLE").replace('"HOLE"', formula))
    err = refused(capsys, "E0731", "export", tmp_path / "s.json", "--format", "ltl")
    assert "nests too deeply" in err and "s.json:1:1\n" not in err


# ----------------------------------------------------------------------------- region sizes

ROOMS = """map rooms
region G1 box (0, 0) (3, 4)
region G2 box (7, 0) (10, 4)
region passage box (3, {lo}) (7, {hi})
region closet box (0, 4) (0.4, 4.4)
"""


def rooms(width: float) -> str:
    return ROOMS.format(lo=2 - width / 2, hi=2 + width / 2)


def test_a_goal_region_too_small_for_the_robot(capsys, tmp_path):
    path = mission(tmp_path, "robot r is a holonomic starting in G1\nr patrols G1 and closet\n", rooms(2))
    err = refused(capsys, "E0406", "export", path, "--format", "ltl")
    assert "region `closet` is too small for robot `r`" in err and "m.rml:4:1" in err


def test_a_start_region_too_small_for_the_robot(capsys, tmp_path):
    path = mission(tmp_path, "robot r is a holonomic starting in closet\nr patrols G1\n", rooms(2))
    err = refused(capsys, "E0406", "export", path, "--format", "ltl")
    assert "m.rml:3:36" in err


def test_a_passage_too_narrow_on_the_only_way_to_a_goal(capsys, tmp_path):
    # a holonomic robot has radius 0.35 m; with the planner's margin of 0.1 m it needs 0.9 m
    path = mission(tmp_path, "robot r is a holonomic starting in G1\nr patrols G1 and G2\n", rooms(0.8))
    err = refused(capsys, "E0406", "export", path, "--format", "ltl")
    assert "region `passage` is too small" in err and "every way from `G1` to `G2` crosses it" in err


def test_a_region_too_small_but_not_needed_is_a_warning(capsys, tmp_path):
    out = tmp_path / "m.ltl"
    path = mission(tmp_path, "robot r is a holonomic starting in G1\nr patrols G1 and G2\n", rooms(1))
    status, _, err = run(capsys, "export", path, "--format", "ltl", "-o", out)
    assert status == 0, err
    assert "warning[W0407]: region `closet` is too small for robot `r`" in err
    assert "passage" not in err          # 1 m holds the 0.9 m disc
    path.write_text(HEAD + "robot r is a holonomic starting in G1\nr patrols G1 and G2\nr avoids closet\n")
    status, _, err = run(capsys, "export", path, "--format", "ltl", "-o", out)
    assert status == 0 and "W0407" not in err, err


def test_a_small_robot_fits_where_a_large_one_does_not(capsys, tmp_path):
    path = mission(tmp_path, "model mouse is a holonomic with radius 0.05\nrobot r is a mouse starting in G1\n"
                   "r patrols G1 and closet\n", rooms(0.8))
    status, _, err = run(capsys, "export", path, "--format", "ltl", "-o", tmp_path / "m.ltl")
    assert status == 0 and "E0406" not in err and "W0407" not in err, err


def test_the_margin_is_the_planners():
    from rmc.compiler.frontend.lower import LowerOptions
    from rmc.runtime.planner import Settings

    assert LowerOptions().planner_margin == Settings().epsilon

