"""A fresh virtual environment with a non-editable install runs `rmc` on an example (package data ok)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

from conftest import EXAMPLES, REPO


@pytest.mark.slow
def test_fresh_venv_install(tmp_path):
    # Dependencies come from the running environment (a .pth file); rmc itself is installed afresh,
    # not editable, from a copy of the repository.
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    python = env_dir / "bin" / "python"
    purelib = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                             capture_output=True, text=True, check=True).stdout.strip()
    parent = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (Path(purelib) / "_parent_env.pth").write_text("\n".join(sorted(parent)) + "\n")
    build_src = tmp_path / "src"
    shutil.copytree(REPO, build_src, ignore=shutil.ignore_patterns(".git", ".venv", "build", "*.egg-info",
                                                                  "__pycache__", ".hypothesis"))
    subprocess.run([python, "-m", "pip", "install", "-q", "--no-deps", str(build_src)], check=True,
                   cwd=tmp_path)
    work = tmp_path / "work"
    shutil.copytree(EXAMPLES / "garbage_collection", work)
    clean_env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    result = subprocess.run([env_dir / "bin" / "rmc", "check", "garbage_collection.rml", "--json", "--no-revision"],
                            cwd=work, capture_output=True, text=True, env=clean_env)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["mission"] == "garbage_collection"
    where = subprocess.run([python, "-c", "import rmc, rmc.grammar; print(rmc.__file__)"], cwd=work,
                           capture_output=True, text=True, env=clean_env, check=True).stdout
    assert str(env_dir) in where, f"rmc was imported from {where}, not from the fresh install"
    assert sys.prefix not in where
