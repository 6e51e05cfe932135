"""Hostile input to the command line: files a mission names, output folders, option values, terminal
escapes. Each case is a regression test: a located diagnostic with exit code 1, never a traceback, an
internal error, a hang or a leak of a file's contents."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from rmc.compiler.cli import MAX_ERRORS_SHOWN, main
from rmc.compiler.frontend.sources import MAX_TEXT_BYTES

REPO = Path(__file__).resolve().parents[2]
EXAMPLE1 = REPO / "examples" / "example1"
SECRET = "top-secret-line"


@pytest.fixture
def mission(tmp_path):
    """example1 copied into tmp_path/m/, with a way to point its `use map` elsewhere."""
    folder = tmp_path / "m"
    folder.mkdir()
    shutil.copy(EXAMPLE1 / "example1.rmap", folder)
    text = (EXAMPLE1 / "example1.rml").read_text(encoding="utf-8")

    def write(map_path: str, extra: str = "") -> Path:
        lines = [f'use map "{map_path}"' if line.startswith("use map") else line for line in text.splitlines()]
        path = folder / "m.rml"
        path.write_text("\n".join(lines) + "\n" + extra, encoding="utf-8")
        return path

    return write


def run(capsys, *argv: str) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    text = out.out + out.err
    assert "Traceback" not in text and "E9999" not in text, text
    return code, text


def check(capsys, path: Path, *extra: str) -> tuple[int, str]:
    return run(capsys, "check", path, "--no-revision", "--json", *extra)


# ---------------------------------------------------------------------- files a mission names

@pytest.mark.parametrize("name", ["/etc/passwd", "/proc/self/environ", "../outside.rmap", "/dev/zero"])
def test_a_map_outside_the_missions_folder_is_not_read(capsys, tmp_path, mission, name):
    (tmp_path / "outside.rmap").write_text(f"{SECRET}\n", encoding="utf-8")
    code, text = check(capsys, mission(name))
    assert code == 1 and "error[E0505]" in text and "--allow-path" in text
    assert SECRET not in text and "root:" not in text and "PATH=" not in text


def test_a_symbolic_link_out_of_the_folder_is_followed_before_the_check(capsys, tmp_path, mission):
    (tmp_path / "secret.rmap").write_text(f"{SECRET}\n", encoding="utf-8")
    path = mission("link.rmap")
    (path.parent / "link.rmap").symlink_to(tmp_path / "secret.rmap")
    code, text = check(capsys, path)
    assert code == 1 and "error[E0505]" in text and SECRET not in text


def test_allow_path_opens_a_folder(capsys, tmp_path, mission):
    shared = tmp_path / "maps"
    shared.mkdir()
    shutil.copy(EXAMPLE1 / "example1.rmap", shared)
    path = mission("../maps/example1.rmap")
    assert check(capsys, path)[0] == 1
    code, text = check(capsys, path, "--allow-path", shared)
    assert code == 0, text


def test_a_fifo_is_refused_without_waiting_for_a_writer(capsys, mission):
    path = mission("pipe.rmap")
    os.mkfifo(path.parent / "pipe.rmap")
    code, text = check(capsys, path)
    assert code == 1 and "E0501" in text and "not a regular file" in text


def test_a_device_is_refused_even_when_its_folder_is_allowed(capsys, mission):
    code, text = check(capsys, mission("/dev/zero"), "--allow-path", "/dev")
    assert code == 1 and "E0501" in text and "not a regular file" in text


def test_files_beyond_the_size_cap_are_not_read(capsys, mission):
    path = mission("huge.rmap")
    with open(path.parent / "huge.rmap", "wb") as f:
        f.truncate(MAX_TEXT_BYTES + 1)     # sparse: no disk, and no memory if read up to the cap only
    code, text = check(capsys, path)
    assert code == 1 and "E0501" in text and "larger than" in text


def test_a_mesh_outside_the_maps_folder_is_not_read(capsys, tmp_path):
    (tmp_path / "secret.stl").write_text(f"solid {SECRET}\nendsolid\n", encoding="utf-8")
    folder = tmp_path / "map"
    folder.mkdir()
    path = folder / "m.rmap"
    path.write_text('map m\ndimension 3\nregion a box (0, 0, 0) (1, 1, 1)\nregion b mesh "../secret.stl"\n',
                    encoding="utf-8")
    code, text = check(capsys, path)
    assert code == 1 and "error[E0505]" in text and "mesh file" in text and SECRET not in text


def test_after_twenty_errors_only_their_count_is_printed(capsys, tmp_path, mission):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "bad.rmap").write_text("".join(f"line {i} is not a map statement\n" for i in range(60)), encoding="utf-8")
    code, text = check(capsys, mission("../bad/bad.rmap"), "--allow-path", bad)
    assert code == 1
    assert text.count("error[E0001]") == MAX_ERRORS_SHOWN
    assert "... and 40 more errors" in text and "line 59 " not in text


# ---------------------------------------------------------------------- terminal escapes

@pytest.mark.parametrize("escape", ["\x1b]52;c;ZXZpbA==\x07", "\x1b[2J\x1b[H", "\r\x1b[1A", "\u202e", "\x9b31m"])
def test_diagnostics_never_echo_control_characters(capsys, mission, escape):
    code, text = check(capsys, mission("example1.rmap", extra=f"blue patrols G1 {escape} and G2\n"))
    assert code == 1 and "error[" in text
    assert not any(ch in text for ch in escape if not ch.isprintable()), repr(text)
    assert "\ufffd" in text


def test_an_escape_in_a_file_name_is_not_echoed(capsys, tmp_path):
    path = tmp_path / "evil\x1b[2J.rml"
    code, text = run(capsys, "check", path)
    assert code == 1 and "\x1b" not in text


# ---------------------------------------------------------------------- outputs and options

def test_compile_into_a_file_is_refused_before_any_work(capsys, tmp_path):
    target = tmp_path / "afile"
    target.write_text("keep me\n", encoding="utf-8")
    code, text = run(capsys, "compile", EXAMPLE1 / "example1.rml", "-o", target)
    assert code == 1 and "E0508" in text and "not a folder" in text
    assert target.read_text(encoding="utf-8") == "keep me\n"
    code, text = run(capsys, "compile", EXAMPLE1 / "example1.rml", "-o", target / "sub")
    assert code == 1 and "E0508" in text


def test_compile_into_a_symbolic_link_is_refused(capsys, tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (tmp_path / "out").symlink_to(elsewhere)
    code, text = run(capsys, "compile", EXAMPLE1 / "example1.rml", "-o", tmp_path / "out")
    assert code == 1 and "E0508" in text and "symbolic link" in text
    assert list(elsewhere.iterdir()) == []


def test_export_to_a_missing_folder_is_a_diagnostic(capsys, tmp_path):
    code, text = run(capsys, "export", EXAMPLE1 / "example1.rml", "-f", "ltl", "-o", tmp_path / "no" / "x.ltl")
    assert code == 1 and "E0508" in text


@pytest.mark.parametrize("argv", [
    ("synth", "--max-states", "0"), ("synth", "--max-states", "-5"), ("synth", "--max-states", "many"),
    ("check", "--max-iterations", "0"), ("compile", "--max-iterations", "-1"), ("compile", "--max-states", "0"),
])
def test_counts_must_be_positive(capsys, argv):
    command, *options = argv
    code, text = run(capsys, command, EXAMPLE1 / "example1.rml", *options)
    assert code == 1 and ("at least 1" in text or "whole number" in text)


# ---------------------------------------------------------------------- packages from the command line

TINY_MAP = "map tiny\nregion a box (0, 0) (2, 2)\nregion b box (2, 0) (4, 2)\n"
TINY = 'use map "tiny.rmap"\nrobot r is a holonomic starting in a\nr patrols a and b\n'


def tiny(folder: Path, name: str = "tiny.rml") -> Path:
    (folder / "tiny.rmap").write_text(TINY_MAP, encoding="utf-8")
    (folder / name).write_text(TINY, encoding="utf-8")
    return folder / name


def test_a_file_stem_that_is_no_identifier_names_the_package_with_a_warning(capsys, tmp_path):
    code, text = run(capsys, "compile", tiny(tmp_path, "a-b.rml"), "-o", tmp_path / "out")
    assert code == 0 and "warning[W0801]" in text and "a_b_controller" in text
    assert (tmp_path / "out" / "a_b_controller" / "a_b_controller" / "__init__.py").is_file()


def test_a_link_planted_at_the_packages_place_is_a_diagnostic(capsys, tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "tiny_controller").symlink_to(elsewhere)
    code, text = run(capsys, "compile", tiny(tmp_path), "-o", tmp_path / "out")
    assert code == 1 and "error[E0508]" in text and "symbolic link" in text
    assert list(elsewhere.iterdir()) == []


def test_verify_accepts_a_fresh_package_and_names_each_change(capsys, tmp_path):
    assert run(capsys, "compile", tiny(tmp_path), "-o", tmp_path / "out")[0] == 0
    project = tmp_path / "out" / "tiny_controller"
    code, text = run(capsys, "verify", project)
    assert code == 0 and "intact" in text
    init = project / "tiny_controller" / "__init__.py"
    init.write_text(init.read_text(encoding="utf-8") + "\nprint('hi')\n", encoding="utf-8")
    (project / "tiny_controller" / "data" / "extra.json").write_text("{}\n", encoding="utf-8")
    workspace = project / "tiny_controller" / "data" / "workspace.json"
    workspace.write_text(workspace.read_text(encoding="utf-8").replace("2", "3", 1), encoding="utf-8")
    code, text = run(capsys, "verify", project)
    assert code == 1 and text.count("error[E1002]") == 3
    assert "__init__.py" in text and "extra.json" in text and "workspace.json" in text


def test_simulate_checks_its_options_before_compiling(capsys, tmp_path):
    code, text = run(capsys, "simulate", tiny(tmp_path), "--duration", "nan")
    assert code == 1 and "--duration" in text and "compiled" not in text
    code, text = run(capsys, "simulate", tiny(tmp_path), "--plot", tmp_path / "run.jpg")
    assert code == 1 and ".png or .svg" in text and "compiled" not in text
