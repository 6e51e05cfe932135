"""`rmc compile`: the generated package — its files, determinism, and that it runs without the compiler."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from rmc.compiler.cli import main
from rmc.runtime.integrity import verify
from conftest import EXAMPLES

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
    files = sorted(str(p.relative_to(package)) for p in package.rglob("*") if p.is_file())
    assert files == ["README.md", f"{name}/__init__.py", f"{name}/__main__.py", f"{name}/data/assumptions.json",
                     f"{name}/data/automaton.json", f"{name}/data/manifest.json", f"{name}/data/models.json",
                     f"{name}/data/workspace.json", "pyproject.toml"]


def test_manifest_golden(package, golden, monkeypatch):
    text = (package / "example1_controller" / "data" / "manifest.json").read_text()
    manifest = json.loads(text)
    assert manifest["passes"] == ["encode-motion", "add-deadlock-memory"]
    assert manifest["source"]["file"] == "example1.rml"
    assert manifest["automaton"]["states"] > 0 and not manifest["automaton"]["recovery"]
    golden.check("codegen/example1.manifest.json", text)


def test_manifest_lists_the_hashes_of_the_files(package):
    data = package / "example1_controller" / "data"
    manifest = json.loads((data / "manifest.json").read_text())
    assert manifest["files"] == {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
                                 for p in sorted(data.iterdir()) if p.name != "manifest.json"}
    assert manifest["code"] == {name: hashlib.sha256((data.parent / name).read_bytes()).hexdigest()
                                for name in ("__init__.py", "__main__.py")}
    assert verify(package) == []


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
from rmc.runtime.controller import Observation, RobotObservation
obs = Observation(0.0, {r: RobotObservation(tuple(ctl.start_position(r)), (0.0, 0.0)) for r in ctl.robots})
cmd = ctl.step(obs)
forbidden = sorted(m for m in sys.modules if m.startswith("rmc.compiler") or m.split(".")[0] in
                   ("lark", "dd", "z3", "cvxpy"))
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
