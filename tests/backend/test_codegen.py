"""`rmc compile`: the generated package — its files, determinism, and that it runs without the compiler."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import tomllib
import venv
from pathlib import Path

import pytest

from rmc.compiler.cli import main
from rmc.compiler.backend.codegen import RUNTIME_REQUIREMENTS
from rmc.runtime.integrity import RUNTIME, RUNTIME_FILES, verify
from conftest import EXAMPLES, REPO

EXAMPLE1 = EXAMPLES / "example1" / "example1.rml"


def compile_to(out: Path, mission: Path = EXAMPLE1, *extra: str) -> Path:
    code = main(["compile", str(mission), "-o", str(out), "--json", *extra])
    assert code == 0
    return out / f"{mission.stem}_controller"


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    return compile_to(tmp_path_factory.mktemp("build"))


def test_package_layout(package):
    name = "example1_controller"
    files = sorted(p.relative_to(package).as_posix() for p in package.rglob("*") if p.is_file())
    assert files == sorted(["README.md", f"{name}/__init__.py", f"{name}/__main__.py", f"{name}/data/assumptions.json",
                            f"{name}/data/automaton.json", f"{name}/data/manifest.json", f"{name}/data/models.json",
                            f"{name}/data/workspace.json", "pyproject.toml"] + [f"{name}/{f}" for f in RUNTIME_FILES])


def test_the_copy_of_the_runtime_is_the_whole_runtime(package):
    # every module and data file of rmc.runtime and rmc.stdlib is copied, byte for byte
    here = sorted(p.relative_to(REPO).as_posix() for folder in ("runtime", "stdlib") for p in (REPO / folder).rglob("*")
                  if p.suffix in (".py", ".json") and "__pycache__" not in p.parts)
    assert sorted(f[len(RUNTIME) + 1:] for f in RUNTIME_FILES) == sorted(here + ["__init__.py"])
    copy = package / "example1_controller" / RUNTIME
    for rel in here:
        assert (copy / rel).read_bytes() == (REPO / rel).read_bytes(), rel
    assert "__version__ = '0.1.0'" in (copy / "__init__.py").read_text()


def test_the_package_depends_on_numpy_and_scipy_only(package):
    meta = tomllib.loads((package / "pyproject.toml").read_text())
    assert meta["project"]["dependencies"] == ["numpy>=1.26", "scipy>=1.11"] == list(RUNTIME_REQUIREMENTS)
    # the same bounds as rmc's own
    ours = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert set(RUNTIME_REQUIREMENTS) <= set(ours["dependencies"])
    assert ours["name"] == "reactive-mission-compiler"


def runtime_digests_masked(manifest: dict) -> dict:
    """The manifest with the sha256 of the runtime's copy replaced by a placeholder once checked against
    rmc's own files, so that the golden does not change with every edit of the runtime."""
    code = dict(manifest["code"])
    for name in RUNTIME_FILES:
        rel = name[len(RUNTIME) + 1:]
        if rel != "__init__.py":
            assert code[name] == hashlib.sha256((REPO / rel).read_bytes()).hexdigest(), name
            code[name] = f"sha256 of rmc/{rel}"
    return manifest | {"code": code}


def test_manifest_golden(package, golden, monkeypatch):
    text = (package / "example1_controller" / "data" / "manifest.json").read_text()
    manifest = json.loads(text)
    assert manifest["passes"] == ["encode-motion", "add-deadlock-memory"]
    assert manifest["source"]["file"] == "example1.rml"
    assert manifest["automaton"]["states"] > 0 and not manifest["automaton"]["recovery"]
    golden.check("codegen/example1.manifest.json", json.dumps(runtime_digests_masked(manifest), indent=1,
                                                               sort_keys=True) + "\n")


def test_manifest_lists_the_hashes_of_the_files(package):
    data = package / "example1_controller" / "data"
    manifest = json.loads((data / "manifest.json").read_text())
    assert manifest["files"] == {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
                                 for p in sorted(data.iterdir()) if p.name != "manifest.json"}
    assert manifest["code"] == {name: hashlib.sha256((data.parent / name).read_bytes()).hexdigest()
                                for name in ("__init__.py", "__main__.py") + RUNTIME_FILES}
    assert verify(package) == []


def test_verify_reports_an_edited_or_added_runtime_file(tmp_path):
    project = compile_to(tmp_path)
    copy = project / "example1_controller" / RUNTIME
    (copy / "runtime" / "planner.py").write_text("FEASIBLE = 'ok'\n")
    (copy / "runtime" / "extra.py").write_text("")
    (copy / "runtime" / "__pycache__").mkdir()
    (copy / "runtime" / "__pycache__" / "x.cpython-311.pyc").write_bytes(b"")      # Python's, not reported
    problems = verify(project)
    assert len(problems) == 2, problems
    assert problems[0].endswith("_rmc/runtime/planner.py: was edited (it is not the code rmc generated for this "
                                "package)")
    assert problems[1].endswith("_rmc/runtime/extra.py: is not a file of this package (the manifest does not "
                                "list it)")


def test_output_is_deterministic(tmp_path, package):
    again = compile_to(tmp_path)
    for p in sorted(package.rglob("*")):
        if p.is_file():
            assert (again / p.relative_to(package)).read_bytes() == p.read_bytes(), p


def test_compile_json_summary(tmp_path, capsys):
    code = main(["compile", str(EXAMPLE1), "-o", str(tmp_path), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0
    assert summary["package"] == "example1_controller"
    assert summary["strategy_checked"] is True
    assert summary["strategy_states"] == summary["strategy_states"] > 0
    assert Path(summary["output"]) == tmp_path / "example1_controller"


def test_compile_rejects_what_it_cannot_compile(tmp_path, capsys):
    assert main(["compile", str(EXAMPLES / "example1" / "example1.rmap"), "-o", str(tmp_path)]) == 1
    assert "takes a mission (.rml)" in capsys.readouterr().err
    assert main(["compile", str(EXAMPLE1), "--baseline", "separation", "--obstacles", "2",
                 "-o", str(tmp_path)]) == 1
    assert "cannot observe" in capsys.readouterr().err


def test_unrealizable_mission_reports_and_writes_nothing(tmp_path, capsys):
    mission = tmp_path / "stuck.rml"
    (tmp_path / "m.rmap").write_text("map m\nregion a box (0, 0) (1, 1)\nregion b box (2, 0) (3, 1)\n")
    mission.write_text('mission stuck\nuse map "m.rmap"\nrobot r is a holonomic starting in a\nr visits b infinitely often\n')
    code = main(["compile", str(mission), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 1
    assert "E090" in err
    assert not (tmp_path / "out" / "stuck_controller").exists()


# Loaded by the generated package in a fresh interpreter: the runtime only.
PROBE = """
import json, sys
import example1_controller as c
ctl = c.Controller(seed=0)
obs = c.Observation(0.0, {r: c.RobotObservation(tuple(ctl.start_position(r)), (0.0, 0.0)) for r in ctl.robots},
                    [c.Obstacle((5.0, 3.0), (0.1, 0.0), radius=0.25)])
cmd = ctl.step(obs)
forbidden = sorted(m for m in sys.modules if m.split(".")[0] in
                   ("rmc", "lark", "dd", "z3", "cvxpy", "clarabel", "matplotlib", "trimesh", "rich"))
print(json.dumps({"forbidden": forbidden, "targets": {r: cmd[r].target for r in ctl.robots},
                  "mission": c.manifest["mission"]}))
"""


def _clean_env(extra_path: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(extra_path)
    return env


def test_generated_package_loads_no_compiler_module(package, tmp_path):
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=tmp_path, env=_clean_env(package),
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result["forbidden"] == []
    assert result["mission"] == "example1"
    assert result["targets"] == {"blue": "G1", "green": "G2"}


def test_python_m_package_simulate(package, tmp_path):
    out = subprocess.run([sys.executable, "-m", "example1_controller", "simulate", "--duration", "5", "--json"],
                         cwd=tmp_path, env=_clean_env(package), capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    metrics = json.loads(out.stdout)
    assert metrics["steps"] == 50 and metrics["collisions"] == 0


@pytest.mark.slow
def test_generated_package_pip_installs(package, tmp_path):
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                    "--target", str(target), str(package)], check=True, cwd=tmp_path)
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=tmp_path, env=_clean_env(target),
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["forbidden"] == []


# Run in a fresh virtual environment that has numpy and scipy and nothing of rmc: the package steps
# its controller on its own copy of the runtime, and its simulator runs without rich or matplotlib.
ALONE = """
import importlib.metadata, importlib.util, json, sys
import example1_controller as c
ctl = c.Controller(seed=0)
positions = {r: tuple(ctl.start_position(r)) for r in ctl.robots}
targets = []
for k in range(5):
    obs = c.Observation(0.1 * k, {r: c.RobotObservation(p, (0.0, 0.0)) for r, p in positions.items()},
                        [c.Obstacle((5.0, 3.0), (0.1, 0.0), radius=0.25)])
    commands = ctl.step(obs)
    targets.append({r: commands[r].target for r in ctl.robots})
print(json.dumps({"rmc": importlib.util.find_spec("rmc") is not None,
                  "loaded": sorted({m.split(".")[0] for m in sys.modules} & {"rmc", "cvxpy", "z3", "dd", "lark",
                                                                              "matplotlib", "trimesh", "rich"}),
                  "requires": importlib.metadata.requires("example1-controller"),
                  "runtime": c.Controller.__mro__[1].__module__, "targets": targets}))
"""


def _site_packages(python: Path) -> Path:
    out = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                         capture_output=True, text=True, check=True)
    return Path(out.stdout.strip())


@pytest.mark.slow
def test_generated_package_runs_in_a_fresh_venv_without_rmc(package, tmp_path):
    # the wheel is built from the project folder alone (offline: the running environment's setuptools)
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", str(wheels),
                    str(package)], check=True, cwd=tmp_path)
    (wheel,) = wheels.glob("example1_controller-*.whl")
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    python = env_dir / "bin" / "python"
    # numpy and scipy come from the running environment (the machine may be offline), and nothing else
    # of it: a folder linking only them, named in a .pth file
    deps = tmp_path / "deps"
    deps.mkdir()
    parent = Path(__import__("numpy").__file__).parent.parent
    for entry in sorted(parent.iterdir()):
        if entry.name.split("-")[0].split(".")[0] in ("numpy", "scipy"):
            (deps / entry.name).symlink_to(entry)
    (_site_packages(python) / "_numpy_scipy.pth").write_text(f"{deps}\n")
    subprocess.run([python, "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)], check=True,
                   cwd=tmp_path)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([python, "-c", ALONE], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result["rmc"] is False and result["loaded"] == []
    assert result["requires"] == list(RUNTIME_REQUIREMENTS)
    assert result["runtime"] == "example1_controller._rmc.runtime.controller"
    assert result["targets"][0] == {"blue": "G1", "green": "G2"} and len(result["targets"]) == 5
    # its simulator: JSON, the plain summary without rich, and a clear refusal of figures without matplotlib
    sim = [python, "-m", "example1_controller", "simulate", "--duration", "3"]
    out = subprocess.run(sim + ["--json"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["steps"] == 30
    out = subprocess.run(sim, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("simulated example1: 3 s, seed 0") and "collisions (true radii)" in out.stdout
    out = subprocess.run(sim + ["--plot", "run.png"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 1 and "Traceback" not in out.stderr
    assert "--plot needs matplotlib, which is not installed" in out.stderr
