"""Shared test fixtures: golden files (`--update-goldens`), repository paths, `../shared` access."""

from __future__ import annotations

import difflib
import importlib.util
import os
import sys
import tempfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"
GOLDEN = Path(__file__).resolve().parent / "golden"
SHARED = Path(os.environ.get("RMC_SHARED", REPO.parent / "shared"))

# rmc's stage cache (`compiler.cache`) never touches the user's cache folder from tests: fixtures wider
# than a test share one folder of this run, and every test gets an empty one of its own
os.environ["RMC_CACHE_DIR"] = tempfile.mkdtemp(prefix="rmc-test-cache-")


@pytest.fixture(autouse=True)
def _empty_stage_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("RMC_CACHE_DIR", str(tmp_path_factory.mktemp("rmc-cache")))


def bench_script(name: str):
    """A script of bench/ as a module (registered, as dataclasses need their module)."""
    spec = importlib.util.spec_from_file_location(f"bench_{name}", REPO / "bench" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def compile_on_example1_map(tmp_path_factory, name: str, mission: str) -> Path:
    """The controller package of `mission` (RML text using example1's map), compiled as `name`.rml into
    a temporary folder; its project folder."""
    import contextlib
    import io
    import shutil

    from rmc.compiler.cli import main

    src = tmp_path_factory.mktemp("mission")
    shutil.copy(EXAMPLES / "example1" / "example1.rmap", src / "example1.rmap")
    (src / f"{name}.rml").write_text(mission, encoding="utf-8")
    out = tmp_path_factory.mktemp("build")
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["compile", str(src / f"{name}.rml"), "-o", str(out), "--json"]) == 0
    return out / f"{name}_controller"


def doc_table(lines: list[str], header: str, after: int = 0) -> list[str]:
    """The rows of the table of a document (its lines) headed by the two lines of `header` (the first
    such table from line `after` on)."""
    heading, separator = header.splitlines()
    assert heading in lines[after:], f"no table headed {heading!r}"
    start = lines.index(heading, after)
    assert lines[start + 1] == separator, f"the table {heading!r} has another separator"
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append(line)
    return rows


def pytest_addoption(parser):
    parser.addoption("--update-goldens", action="store_true", default=False,
                     help="rewrite golden files from the current output instead of comparing")


class Golden:
    """Compares text with a file under tests/golden/, or rewrites it with --update-goldens."""

    def __init__(self, update: bool):
        self.update = update

    def check(self, relpath: str | Path, actual: str) -> None:
        path = GOLDEN / relpath
        if self.update:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(actual, encoding="utf-8")
            return
        if not path.exists():
            pytest.fail(f"golden file {path.relative_to(REPO)} is missing; run pytest --update-goldens")
        expected = path.read_text(encoding="utf-8")
        if expected != actual:
            diff = "".join(difflib.unified_diff(expected.splitlines(True), actual.splitlines(True),
                                                f"golden/{relpath}", "actual"))
            pytest.fail(f"output differs from golden/{relpath} (pytest --update-goldens to accept):\n{diff}")


@pytest.fixture
def golden(request) -> Golden:
    return Golden(request.config.getoption("--update-goldens"))


@pytest.fixture
def shared() -> Path:
    """The `../shared` folder of developer machines and CI; tests using it skip without it."""
    if not SHARED.is_dir():
        pytest.skip("../shared is not available (a user's clone has none)")
    return SHARED
