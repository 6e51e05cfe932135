"""Generated packages against hostile input: mission file names that try to inject code or are no
Python names, output folders with planted links or stale files, damaged or edited package data, and
missions with their own robot models."""

from __future__ import annotations

import base64
import hashlib
import json
import os
import shutil
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

from rmc.compiler.backend import codegen
from rmc.compiler.cli import main
from rmc.compiler.backend.codegen import PackageWriteError, automaton_of, naming_warnings, write_package
from rmc.compiler.frontend.driver import compile_spec
from rmc.compiler.synth import synthesize
from rmc.runtime import models as md
from rmc.runtime.controller import ControllerError, Package
from rmc.runtime.integrity import verify

MAP = "map tiny\nregion a box (0, 0) (2, 2)\nregion b box (2, 0) (4, 2)\n"
BODY = 'use map "tiny.rmap"\nrobot r is a holonomic starting in a\nr patrols a and b\n'
INJECTION = 'm""";__import__("os").system("id>X");""".rml'


def write_mission(folder: Path, filename: str, text: str = BODY) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "tiny.rmap").write_text(MAP, encoding="utf-8")
    path = folder / filename
    path.write_text(text, encoding="utf-8")
    return path


def compile_mission(path: Path, out: Path) -> Path:
    """Compile in-process; the project folder written under `out`."""
    assert main(["compile", str(path), "-o", str(out), "--json"]) == 0
    (project,) = [p for p in out.iterdir() if not p.name.startswith(".")]
    return project


def clean_env(path: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(path)
    env.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    return env


def run_python(code: str, path: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code, *args], cwd=cwd, env=clean_env(path),
                          capture_output=True, text=True)


IMPORT = """
import importlib, json, sys
c = importlib.import_module(sys.argv[1])
from rmc.runtime.controller import Observation, RobotObservation
ctl = c.Controller(seed=0)
obs = Observation(0.0, {r: RobotObservation(tuple(ctl.start_position(r)), (0.0, 0.0)) for r in ctl.robots})
cmd = ctl.step(obs)
print(json.dumps({"mission": c.MISSION, "manifest": c.manifest["mission"], "doc": c.__doc__,
                  "targets": {r: cmd[r].target for r in ctl.robots}}))
"""


# ------------------------------------------------------------------------------ names

@pytest.mark.parametrize("filename, package", [
    (INJECTION, None),
    ("a-b.rml", "a_b_controller"),
    ("1abc.rml", "m_1abc_controller"),
    ('q\'uo"te\nline.rml', "q_uo_te_line_controller"),
    ("mïssion_ü\u202e.rml", "m_ssion____controller"),
    ("class.rml", "class_controller"),
])
def test_hostile_file_names_give_importable_packages_that_run_nothing(tmp_path, filename, package):
    source = write_mission(tmp_path / "src", filename)
    project = compile_mission(source, tmp_path / "out")
    name = project.name
    assert package is None or name == package
    assert name.isidentifier() and name.isascii()
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    out = run_python(IMPORT, project, cwd, name)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    stem = filename[:-len(".rml")]
    assert result["mission"] == result["manifest"] == stem
    assert result["targets"] == {"r": "a"}
    assert codegen.escaped(stem) in result["doc"]
    for folder in (cwd, project, tmp_path / "src", tmp_path / "out"):
        assert not (folder / "X").exists()
    assert verify(project) == []
    # the project metadata reads back as what was meant
    import tomllib

    meta = tomllib.loads((project / "pyproject.toml").read_text(encoding="utf-8"))
    assert meta["project"]["description"].startswith(f"Controller for the mission {stem},")
    assert meta["tool"]["setuptools"]["packages"] == [name]
    readme = (project / "README.md").read_text(encoding="utf-8")
    assert all(ch.isprintable() or ch == "\n" for ch in readme)


def test_the_renamed_package_comes_with_a_warning(tmp_path):
    mission = compile_spec(write_mission(tmp_path, "a-b.rml")).mission
    (warning,) = naming_warnings(mission)
    assert warning.code == "W0801" and warning.severity == "warning"
    assert warning.message == ("the package is named `a_b_controller` since the mission's name `a-b` is not a "
                               "Python identifier")
    assert warning.help == "add a line `mission a_b` to the mission file"
    assert "a-b.rml:1:1" in warning.render()
    odd = compile_spec(write_mission(tmp_path, "new\nline.rml")).mission
    (warning,) = naming_warnings(odd)
    assert "`new\\nline`" in warning.message and "\n" not in warning.message
    assert naming_warnings(compile_spec(write_mission(tmp_path, "fine.rml")).mission) == []


def test_a_keyword_as_mission_name_is_an_importable_package(tmp_path):
    source = write_mission(tmp_path / "src", "k.rml", "mission class\n" + BODY)
    assert naming_warnings(compile_spec(source).mission) == []
    project = compile_mission(source, tmp_path / "out")
    assert project.name == "class_controller"
    out = run_python(IMPORT, project, tmp_path, project.name)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["mission"] == "class"


def test_long_names_are_cut_to_an_identifier_with_a_hash():
    name, changed = codegen.derive_package_name("x" * 300)
    assert changed and name.isidentifier() and len(name) == codegen.MAX_NAME + len("_controller")
    assert codegen.derive_package_name("x" * 301)[0] != name


# ------------------------------------------------------------------------------ the output folder

@pytest.fixture(scope="module")
def parts(tmp_path_factory):
    """What `write_package` takes, for the tiny mission."""
    source = write_mission(tmp_path_factory.mktemp("src"), "tiny.rml")
    compiled = compile_spec(source)
    strategy = synthesize(compiled.spec, strategy=True).strategy
    return compiled.mission, compiled.spec, automaton_of(strategy, compiled.spec)


def write(out: Path, parts) -> Path:
    mission, spec, automaton = parts
    return write_package(out, mission, spec, automaton, options={}, revisions=[], stats={})


def test_recompiling_writes_afresh(tmp_path, parts):
    project = write(tmp_path, parts)
    data = project / "tiny_controller" / "data"
    (data / "stale.json").write_text("{}")
    (project / "notes.txt").write_text("old")
    assert verify(project) != []
    again = write(tmp_path, parts)
    assert again == project
    assert not (data / "stale.json").exists() and not (project / "notes.txt").exists()
    assert verify(project) == []
    assert [p.name for p in tmp_path.iterdir()] == ["tiny_controller"]     # no temporary folder left


def test_a_link_planted_in_the_package_is_not_followed(tmp_path, parts):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "keep.txt").write_text("mine")
    project = write(tmp_path / "out", parts)
    data = project / "tiny_controller" / "data"
    shutil.rmtree(data)
    data.symlink_to(elsewhere, target_is_directory=True)
    write(tmp_path / "out", parts)
    assert sorted(p.name for p in elsewhere.iterdir()) == ["keep.txt"]
    assert (elsewhere / "keep.txt").read_text() == "mine"
    assert data.is_dir() and not data.is_symlink()
    assert verify(project) == []


def test_a_project_folder_that_is_a_link_is_refused(tmp_path, parts):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    (out / "tiny_controller").symlink_to(elsewhere, target_is_directory=True)
    with pytest.raises(PackageWriteError, match="tiny_controller` is a symbolic link"):
        write(out, parts)
    assert list(elsewhere.iterdir()) == []
    assert (out / "tiny_controller").is_symlink()
    (out / "tiny_controller").unlink()
    (out / "tiny_controller").symlink_to(tmp_path / "nowhere")            # a dangling link too
    with pytest.raises(PackageWriteError, match="symbolic link"):
        write(out, parts)
    assert not (tmp_path / "nowhere").exists()


def test_what_cannot_be_written_is_a_package_write_error(tmp_path, parts):
    (tmp_path / "file").write_text("x")
    with pytest.raises(PackageWriteError, match="file`: it exists and is not a folder"):
        write(tmp_path / "file", parts)
    with pytest.raises(PackageWriteError, match="cannot create the output folder"):
        write(tmp_path / "file" / "below", parts)
    (tmp_path / "out" / "tiny_controller").mkdir(parents=True)
    (tmp_path / "out" / "tiny_controller" / "thesis.tex").write_text("years of work")
    with pytest.raises(PackageWriteError, match="not a controller package rmc wrote"):
        write(tmp_path / "out", parts)
    assert (tmp_path / "out" / "tiny_controller" / "thesis.tex").read_text() == "years of work"
    (tmp_path / "plain").mkdir()
    (tmp_path / "plain" / "tiny_controller").write_text("x")
    with pytest.raises(PackageWriteError, match="exists and is not a folder"):
        write(tmp_path / "plain", parts)


def test_a_failed_write_keeps_the_previous_package(tmp_path, parts, monkeypatch):
    project = write(tmp_path, parts)

    def full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    def denied(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(codegen, "open", full, raising=False)
    with pytest.raises(PackageWriteError, match="tiny_controller`: No space left on device"):
        write(tmp_path, parts)
    monkeypatch.setattr(codegen.tempfile, "mkdtemp", denied)
    with pytest.raises(PackageWriteError, match=f"output folder `{tmp_path}`: Permission denied"):
        write(tmp_path, parts)
    monkeypatch.undo()
    assert verify(project) == []
    assert [p.name for p in tmp_path.iterdir()] == ["tiny_controller"]


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0, reason="permissions do not bind root")
def test_an_output_folder_without_write_permission(tmp_path, parts):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(PackageWriteError, match="locked"):
            write(locked, parts)
    finally:
        locked.chmod(0o700)


# ------------------------------------------------------------------------------ damaged packages

@pytest.fixture(scope="module")
def built(tmp_path_factory):
    source = write_mission(tmp_path_factory.mktemp("src"), "tiny.rml")
    return compile_mission(source, tmp_path_factory.mktemp("out"))


@pytest.fixture
def package(built, tmp_path):
    """A copy of the built package to damage; its data directory."""
    copy = tmp_path / built.name
    shutil.copytree(built, copy)
    return copy / built.name / "data"


def rehash(data: Path) -> None:
    """Record the data files' current hashes in the manifest, as an editor that knows the format would."""
    manifest = json.loads((data / "manifest.json").read_text())
    for name in manifest["files"]:
        if (data / name).exists():
            manifest["files"][name] = hashlib.sha256((data / name).read_bytes()).hexdigest()
    (data / "manifest.json").write_text(json.dumps(manifest))


def edit(data: Path, name: str, change) -> None:
    doc = json.loads((data / name).read_text())
    change(doc)
    (data / name).write_text(json.dumps(doc))
    rehash(data)


def array_of(doc: dict, key: str) -> np.ndarray:
    dtype = {"values": "<u2", "goal": "<u2", "offsets": "<u4", "successors": "<u4"}[key]
    return np.frombuffer(zlib.decompress(base64.b64decode(doc[key])), dtype=dtype).astype(np.int64)


def pack(a: np.ndarray, key: str) -> str:
    dtype = {"values": "<u2", "goal": "<u2", "offsets": "<u4", "successors": "<u4"}[key]
    return base64.b64encode(zlib.compress(np.asarray(a, dtype=dtype).tobytes())).decode()


def load_error(data: Path) -> str:
    with pytest.raises(ControllerError) as exc:
        Package.load(data)
    return str(exc.value)


def test_an_intact_copy_loads(package):
    assert len(Package.load(package).automaton) > 0
    assert verify(package) == []


def test_a_flipped_byte_is_caught_by_the_hash(package):
    path = package / "automaton.json"
    blob = bytearray(path.read_bytes())
    blob[len(blob) // 2] ^= 0x01
    path.write_bytes(bytes(blob))
    message = load_error(package)
    assert "data/automaton.json:" in message and "sha256 in `files.automaton.json`" in message
    assert any("automaton.json: does not match" in p for p in verify(package))


def test_a_flipped_byte_behind_a_matching_hash_names_the_array(package):
    def flip(doc):
        text = doc["values"]
        doc["values"] = text[:10] + ("A" if text[10] != "A" else "B") + text[11:]
    edit(package, "automaton.json", flip)
    message = load_error(package)
    assert "data/automaton.json: `values`" in message


def zlib_bomb(mebibytes: int) -> bytes:
    """A zlib stream of `mebibytes` MiB of zeros, a thousandth of that long, made without inflating it:
    one fully flushed deflate block, repeated."""
    co = zlib.compressobj(9, zlib.DEFLATED, -15)
    block = co.compress(bytes(1 << 20)) + co.flush(zlib.Z_FULL_FLUSH)
    n = mebibytes << 20
    return b"\x78\xda" + block * mebibytes + co.flush() + ((((n % 65521) << 16) | 1)).to_bytes(4, "big")


BOMB = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))
from rmc.runtime.controller import ControllerError, Package
try:
    Package.load(sys.argv[1])
except ControllerError as exc:
    print(exc)
    # the high-water mark of this process's own memory: ru_maxrss would also count the test
    # process it was forked from
    status = open("/proc/self/status").read()
    print(next(line.split()[1] for line in status.splitlines() if line.startswith("VmHWM:")))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="address-space limits as on Linux")
@pytest.mark.parametrize("key", ["values", "successors"])
def test_a_zlib_bomb_is_refused_without_inflating_it(package, tmp_path, key):
    bomb = zlib_bomb(2800)
    assert len(bomb) < 3 * 2**20

    def plant(doc):
        doc[key] = base64.b64encode(bomb).decode()
    edit(package, "automaton.json", plant)
    out = run_python(BOMB, tmp_path, tmp_path, str(package))
    assert out.returncode == 0, out.stderr
    message, peak = out.stdout.strip().splitlines()
    assert "data/automaton.json: `" + key + "`" in message
    assert int(peak) < 512 * 1024          # KiB


def test_a_small_bomb_inflates_no_further_than_its_size(package):
    def plant(doc):
        doc["goal"] = base64.b64encode(zlib.compress(bytes(5_000), 9)).decode()    # 40 characters
    edit(package, "automaton.json", plant)
    assert "`goal` inflates to more than the" in load_error(package)


def test_states_beyond_what_the_runtime_reads(package):
    edit(package, "automaton.json", lambda doc: doc.update(states=5 * 10**7))
    assert "data/automaton.json: `offsets` would hold 50000001 entries (200000004 bytes), more than this " \
        "runtime reads" in load_error(package)
    edit(package, "automaton.json", lambda doc: doc.update(states=10**9))
    assert "data/automaton.json: `states` = 1000000000 is not a number of states this runtime reads" \
        in load_error(package)


def test_an_edited_initial_state(package):
    states = json.loads((package / "automaton.json").read_text())["states"]
    edit(package, "automaton.json", lambda doc: doc.update(initial=[99]))
    assert f"data/automaton.json: `initial[0]` = 99 is not a state (the automaton has {states})" in load_error(package)


def test_python_optimizations_do_not_drop_the_checks(package, tmp_path):
    edit(package, "automaton.json", lambda doc: doc.update(initial=[-1]))
    code = ("import sys\nfrom rmc.runtime.controller import ControllerError, Package\n"
            "try:\n    Package.load(sys.argv[1])\nexcept ControllerError as exc:\n    print(exc)\n")
    out = subprocess.run([sys.executable, "-O", "-c", code, str(package)], cwd=tmp_path, env=clean_env(tmp_path),
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "`initial[0]` = -1 is not a state" in out.stdout


def test_a_value_outside_its_domain(package):
    doc = json.loads((package / "automaton.json").read_text())
    k = len(doc["variables"]) - 1
    variable = doc["variables"][k]
    size = 2 if variable["domain"] is None else len(variable["domain"])

    def change(doc):
        values = array_of(doc, "values").reshape(doc["states"], -1).copy()
        values[1, k] = size + 5
        doc["values"] = pack(values, "values")
    edit(package, "automaton.json", change)
    kind = "Boolean (0 or 1)" if variable["domain"] is None else f"of {size} values"
    assert (f"data/automaton.json: `values` has code {size + 5} for variable `{variable['name']}` in state 1, "
            f"which is {kind}") in load_error(package)


def test_offsets_that_decrease(package):
    def change(doc):
        offsets = array_of(doc, "offsets").copy()
        offsets[1], offsets[2] = offsets[2] + 1, offsets[1]
        doc["offsets"] = pack(offsets, "offsets")
    edit(package, "automaton.json", change)
    assert "data/automaton.json: `offsets[2]`" in load_error(package)
    assert "must not decrease" in load_error(package)


def test_a_successor_out_of_range(package):
    def change(doc):
        successors = array_of(doc, "successors").copy()
        successors[0] = doc["states"]
        doc["successors"] = pack(successors, "successors")
    edit(package, "automaton.json", change)
    assert "`successors[0]`" in load_error(package)


def test_a_bad_hash(package):
    manifest = json.loads((package / "manifest.json").read_text())
    manifest["files"]["workspace.json"] = "0" * 64
    (package / "manifest.json").write_text(json.dumps(manifest))
    assert "data/workspace.json: the file does not match its sha256" in load_error(package)
    manifest["files"]["workspace.json"] = "not a hash"
    (package / "manifest.json").write_text(json.dumps(manifest))
    assert "`files.workspace.json` = 'not a hash' is not a sha256" in load_error(package)


def test_a_manifest_that_is_not_json(package):
    text = (package / "manifest.json").read_text()
    (package / "manifest.json").write_text(text[: len(text) // 2])
    assert "data/manifest.json: the file is not JSON" in load_error(package)
    assert any("manifest.json" in p for p in verify(package))


def test_a_missing_file(package):
    (package / "assumptions.json").unlink()
    assert "data/assumptions.json: the file is missing" in load_error(package)
    assert any("assumptions.json: cannot be read" in p for p in verify(package))


@pytest.mark.parametrize("field, value, shown", [
    (("regions", 1, "shape", "lo", 0), float("nan"), "NaN"),
    (("boundary", "hi", 1), float("inf"), "Infinity"),
    (("obstacles",), [{"name": "o", "shape": {"type": "box", "lo": [0, 0], "hi": [1e999, 1]}}], None),
])
def test_workspace_numbers_that_are_not_finite(package, field, value, shown):
    def change(doc):
        for key in field[:-1]:
            doc = doc[key]
        doc[field[-1]] = value
    edit(package, "workspace.json", change)
    if shown is None:
        (package / "workspace.json").write_text((package / "workspace.json").read_text().replace("Infinity", "1e999"))
        rehash(package)
        where, shown = "obstacles[0].shape.hi[0]", "inf"
    else:
        where = ".".join(str(k) for k in field).replace(".0", "[0]").replace(".1", "[1]")
    assert f"data/workspace.json: `{where}` = {shown} is not a finite number" in load_error(package)


def test_a_workspace_of_the_wrong_dimension(package):
    edit(package, "workspace.json", lambda doc: doc["regions"][0]["shape"]["hi"].append(1.0))
    assert "`regions[0].shape.hi` has 3 entries, not 2" in load_error(package)


def test_an_adjacency_that_is_not_symmetric(package):
    edit(package, "workspace.json", lambda doc: doc["adjacency"][1].__setitem__(1, []))
    assert "data/workspace.json: `adjacency[0]`: `a` lists `b` but not the other way round" in load_error(package)


@pytest.mark.parametrize("change, message", [
    (lambda r: r.update(region="nope"), "`robots[0].region` = 'nope' is not a variable of the automaton"),
    (lambda r: r.update(target="r.region"), "`robots[0].target`: `r.region` is an input of the automaton"),
    (lambda r: r["model"].update(max_speed=-1), "`robots[0].model.max_speed` = -1 is not positive"),
    (lambda r: r["model"].update(controller="warp"), "`robots[0].model.controller` = 'warp' is not one of"),
    (lambda r: r["model"].update(radius="0.3"), "`robots[0].model.radius` = '0.3' is not a number"),
    (lambda r: r.update(start="kitchen"), "`robots[0].start` = 'kitchen' is not a region of map `tiny`"),
    (lambda r: r.update(sensors=[["s", "r.target"]]), "`robots[0].sensors[0][1]`: `r.target` is an output"),
    (lambda r: r.pop("memory"), "`robots[0].memory` is missing"),
])
def test_edited_manifest_robots(package, change, message):
    edit(package, "manifest.json", lambda doc: change(doc["robots"][0]))
    assert f"data/manifest.json: {message}" in load_error(package)


@pytest.mark.parametrize("change, message", [
    (lambda d: d["planner"].update(turbo=1), "`planner.turbo` is not a field this runtime knows"),
    (lambda d: d["planner"].update(dt=0), "`planner.dt` = 0 is not positive"),
    (lambda d: d["sensing"].update(dwell=float("nan")), "`sensing.dwell` = NaN is not a finite number"),
    (lambda d: d["automaton"].update(states=3), "`automaton.states` = 3, but the automaton has"),
    (lambda d: d.update(robots=[]), "`robots` is empty"),
    (lambda d: d.update(version=1), "`version` = 1: this runtime reads rmc-controller version 2"),
])
def test_edited_manifest_settings(package, change, message):
    edit(package, "manifest.json", change)
    assert f"data/manifest.json: {message}" in load_error(package)


@pytest.mark.parametrize("change, message", [
    (lambda d: d["safety"][0].update(formula=["var", "ghost"]), "`safety[0].formula`: 'ghost' is not a variable"),
    (lambda d: d["safety"][0].update(formula=["xor", True]), "'xor' is not an operator of a formula tree"),
    (lambda d: d["initial"][0].update(formula=["next", True]), "`next` in an initial assumption"),
    (lambda d: d["safety"][0].update(formula=["eq", "r.region", "attic"]), "'attic' is not a value of `r.region`"),
    (lambda d: d["safety"][0].update(formula=["next", ["eq", "r.target", "a"]]), "`r.target` is an output"),
])
def test_edited_assumptions(package, change, message):
    edit(package, "assumptions.json", change)
    assert f"data/assumptions.json: " in load_error(package) and message in load_error(package)


def test_deep_formula_trees_are_refused(package):
    def deep(doc):
        f = True
        for _ in range(300):
            f = ["not", f]
        doc["safety"][0]["formula"] = f
    edit(package, "assumptions.json", deep)
    assert "data/assumptions.json: `safety[0].formula" in load_error(package)
    assert "nests deeper than 200 operators" in load_error(package)
    (package / "assumptions.json").write_text('{"initial": [], "safety": ' + "[" * 100_000 + "]" * 100_000 + "}")
    rehash(package)
    assert "data/assumptions.json: the file nests too deeply to be read" in load_error(package)


def test_edited_model_dynamics(package):
    edit(package, "models.json", lambda doc: doc["models"]["holonomic"]["dynamics"].update(max_acceleration=9.0))
    assert "data/models.json: `models.holonomic.dynamics.max_acceleration` = 9.0" in load_error(package)


def test_verify_reports_edited_code(package):
    init = package.parent / "__init__.py"
    init.write_text(init.read_text() + "\nprint('hello')\n")
    (package / "extra.json").write_text("{}")
    problems = verify(package)
    assert any("__init__.py: was edited" in p for p in problems)
    assert any("extra.json: is not a file of this package" in p for p in problems)
    Package.load(package)        # import checks the data only


# ------------------------------------------------------------------------------ custom models

CUSTOM = {
    "tall": ("model tall is a humanoid with radius 0.3\nrobot r is a tall starting in a\n", False),
    "quick": ("model quick is a holonomic with speed 1.5, acceleration 2\nrobot r is a quick starting in a\n", True),
    "humanoid": ("model humanoid is a holonomic with speed 0.5\nrobot r is a humanoid starting in a\n", True),
}

STEP = """
import importlib, json, sys
c = importlib.import_module(sys.argv[1])
from rmc.runtime import models
from rmc.runtime.controller import Observation, RobotObservation
ctl = c.Controller(seed=0)
r = ctl.robots[0]
p = tuple(ctl.start_position(r))
speeds = []
for k in range(5):
    cmd = ctl.step(Observation(0.1 * k, {r: RobotObservation(p, (0.0, 0.0))}))
    speeds.append(float(sum(x * x for x in cmd[r].velocity) ** 0.5))
result = c.simulate(duration=3.0)
model = c.package.robots[0].model
print(json.dumps({"speeds": speeds, "steps": result.metrics["steps"], "collisions": result.metrics["collisions"],
                  "dynamics": models.dynamics(model).__dict__, "target": cmd[r].target}))
"""


@pytest.mark.parametrize("name", sorted(CUSTOM))
def test_custom_models_compile_step_and_simulate(tmp_path, name):
    decl, own_table = CUSTOM[name]
    source = write_mission(tmp_path / "src", "custom.rml",
                           'use map "tiny.rmap"\n' + decl + "r patrols a and b\n")
    project = compile_mission(source, tmp_path / "out")
    doc = json.loads((project / project.name / "data" / "models.json").read_text())
    entry = doc["models"][name]
    assert (entry["table"] is not None) == own_table
    out = run_python(STEP, project, tmp_path, project.name)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result["steps"] == 30 and result["collisions"] == 0
    assert result["target"] == "b" and max(result["speeds"]) > 0
    assert result["dynamics"] == entry["dynamics"]
    if name == "tall":
        assert result["dynamics"] == md.dynamics(md.model("humanoid")).__dict__
    if name == "humanoid":        # a mission's model named like a standard one keeps its own dynamics
        assert result["dynamics"]["controller"] == "lqr_double_integrator"
        assert result["dynamics"]["max_speed"] == 0.5


def test_a_custom_table_is_what_build_table_gives(tmp_path):
    model = md.model("holonomic").adjusted("quick", max_speed=1.5)
    doc = json.loads(md.package_models([model]))
    (dyn, table), = md.load_package_models(doc, [model]).items()
    assert dyn == md.dynamics(model) and md.needs_own_table(model)
    built = md.build_table(model)
    assert np.allclose(table["dv"], built["dv"])
    assert np.all(table["gamma"] >= built["gamma"] - 1e-12) and np.all(table["gamma"] - built["gamma"] <= md.UNIT)
