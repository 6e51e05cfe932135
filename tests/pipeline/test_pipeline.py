"""The compile pipeline (`compiler.pipeline`) and its stage cache (`compiler.cache`): the API, the
revision reused by `rmc explain` and `rmc compile` after `rmc check` with the same package bytes, and
cache entries that are damaged, foreign or stale, each ignored with a warning and revised again."""

from __future__ import annotations

import contextlib
import io
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from rmc.compiler.cache import Cache, Record, revision_key
from rmc.compiler.cli import main
from rmc.compiler.pipeline import Options, Pipeline, compile
from conftest import REPO

CORRIDOR = REPO / "tests" / "data" / "corridor" / "corridor.rml"


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


def files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def entries(folder: Path) -> list[Path]:
    return sorted((folder / "revision").glob("*.json"))


# ------------------------------------------------------------------------------------ the API

def test_compile_returns_every_stage_and_reports_progress_through_one_callback(tmp_path):
    heard: list[tuple[str, str]] = []
    result = compile(CORRIDOR, tmp_path / "out", progress=lambda stage, message: heard.append((stage, message)))
    assert result.realizable and result.problem is None
    assert result.package == tmp_path / "out" / "corridor_controller" and (result.package / "pyproject.toml").is_file()
    assert result.revision.assumptions and result.strategy is not None
    assert result.checks["strategy_checked"] is True
    assert set(result.timings) == {"front", "encode", "revise", "check", "package"}
    assert result.encoded is not None and all(v.is_bool for v in result.encoded.variables)
    assert any(stage == "encode" for stage, _ in heard)
    assert [stage for stage, _ in heard][0] == "front" and [stage for stage, _ in heard][-1] == "package"
    assert any(stage == "revise" and "iteration" in message for stage, message in heard)
    assert result.reused == ()


def test_the_api_writes_the_package_the_command_line_writes(tmp_path):
    result = compile(CORRIDOR, tmp_path / "api")
    code, _, err = run("compile", str(CORRIDOR), "-o", str(tmp_path / "cli"), "--json", "--no-cache")
    assert code == 0, err
    assert files(result.package) == files(tmp_path / "cli" / "corridor_controller")


def test_checks_follow_the_revision_a_later_stage_replaced(tmp_path):
    """Asked for the revision without a strategy, then for the package (a new revision that extracts
    the strategy, the first freed), the pipeline's checks are those of the new revision: the
    strategy's among them, never the first revision's fields again."""
    pipeline = Pipeline(CORRIDOR)
    first = pipeline.revision()
    assert "strategy_checked" not in pipeline.checks(first)
    del first
    root, _ = pipeline.package(tmp_path / "out")
    assert root is not None
    assert pipeline.checks(pipeline.revision())["strategy_checked"] is True
    assert pipeline.result(root).checks["strategy_checked"] is True


def test_options_that_contradict_each_other_are_refused():
    with pytest.raises(ValueError, match="needs deadlock resolution"):
        Options(deadlock_resolution=False, detour=True)
    with pytest.raises(ValueError, match="baseline='separation'"):
        Options(baseline_obstacles=2)
    with pytest.raises(ValueError, match="baseline must be one of"):
        Options(baseline="fig1")


def test_an_unrealizable_mission_gives_no_package_and_says_why(tmp_path):
    mission = tmp_path / "m.rml"
    (tmp_path / "corridor.rmap").write_bytes((CORRIDOR.parent / "corridor.rmap").read_bytes())
    text = CORRIDOR.read_text(encoding="utf-8")
    (mission).write_text(text + "\nbot avoids room_b\n", encoding="utf-8")
    result = compile(mission, tmp_path / "out")
    assert result.package is None and not result.realizable
    assert result.problem is not None and result.problem.code.startswith("E09")
    assert not (tmp_path / "out").exists()


def test_the_readme_python_example_runs(tmp_path):
    """The README's Python example, as written, compiles the garbage mission to a package."""
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    block = re.search(r"The same is available from Python:\n\n```python\n(.*?)```", readme, re.S)
    assert block, "the README has no Python example"
    (tmp_path / "examples").symlink_to(REPO / "examples")
    proc = subprocess.run([sys.executable, "-c", block.group(1)], cwd=tmp_path, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "build" / "garbage_collection_controller" / "pyproject.toml").is_file()
    assert "build/garbage_collection_controller" in proc.stdout


# ------------------------------------------------------------------------------------ the cache

def test_compile_after_check_reuses_the_revision_and_writes_the_same_package(tmp_path):
    cache = tmp_path / "cache"
    code, out, err = run("check", str(CORRIDOR), "--json", "--cache", str(cache))
    assert code == 0, err
    checked = json.loads(out)
    assert checked["revision_reused"] is False and len(entries(cache)) == 1
    code, out, err = run("explain", str(CORRIDOR), "--cache", str(cache))
    assert code == 0 and "note: reused the revision kept in the cache" in err, err
    code, out, err = run("compile", str(CORRIDOR), "-o", str(tmp_path / "cached"), "--json", "--cache", str(cache))
    assert code == 0, err
    compiled = json.loads(out)
    assert compiled["revision_reused"] is True
    assert [r["text"] for r in compiled["revisions"]] == checked["revision_sentences"]
    code, out, err = run("compile", str(CORRIDOR), "-o", str(tmp_path / "fresh"), "--json", "--no-cache")
    assert code == 0 and json.loads(out)["revision_reused"] is False
    assert files(tmp_path / "cached") == files(tmp_path / "fresh")


def test_no_cache_neither_reads_nor_writes(tmp_path, monkeypatch):
    monkeypatch.setenv("RMC_CACHE_DIR", str(tmp_path / "cache"))
    assert run("check", str(CORRIDOR), "--json", "--no-cache")[0] == 0
    assert not (tmp_path / "cache").exists()
    assert run("check", str(CORRIDOR), "--json")[0] == 0       # the default folder is $RMC_CACHE_DIR
    assert len(entries(tmp_path / "cache")) == 1


def test_the_cache_key_ignores_where_the_mission_is_and_its_comments_but_not_its_formulas(tmp_path):
    def key(text: str) -> str:
        folder = tmp_path / str(len(list(tmp_path.iterdir())))
        folder.mkdir()
        (folder / "corridor.rmap").write_bytes((CORRIDOR.parent / "corridor.rmap").read_bytes())
        (folder / "m.rml").write_text(text, encoding="utf-8")
        spec = Pipeline(folder / "m.rml").front.spec
        return revision_key(spec, Options().revision_options())

    text = CORRIDOR.read_text(encoding="utf-8")
    assert key(text) == key("# a comment\n\n" + text)
    assert key(text) != key(text + "\nbot avoids room_b\n")
    spec = Pipeline(CORRIDOR).front.spec
    assert revision_key(spec, Options().revision_options()) != revision_key(spec, Options(weaken=False).revision_options())


def _entry(cache: Path) -> tuple[Path, dict]:
    (path,) = entries(cache)
    return path, json.loads(path.read_text(encoding="utf-8"))


def _rewrite(path: Path, doc: dict, *, digest: bool = True) -> None:
    from rmc.compiler.cache import _digest

    if digest:
        doc["sha256"] = _digest(doc["payload"])
    path.write_text(json.dumps(doc), encoding="utf-8")


def _damage_text(path, doc):
    path.write_text(path.read_text(encoding="utf-8")[:40], encoding="utf-8")


def _damage_digest(path, doc):
    doc["payload"]["iterations"] += 1
    _rewrite(path, doc, digest=False)


def _foreign_version(path, doc):
    doc["rmc"] = "0.0.1"
    _rewrite(path, doc)


def _foreign_key(path, doc):
    doc["key"] = "0" * 64
    _rewrite(path, doc)


def _unknown_region(path, doc):
    doc["payload"]["assumptions"][0]["robots"][0]["region"] = "attic"
    _rewrite(path, doc)


def _stale(path, doc):
    doc["payload"]["assumptions"] = []      # well formed, but the mission is unrealizable without them
    _rewrite(path, doc)


@pytest.mark.parametrize("damage, reason", [
    (_damage_text, "it is damaged"), (_damage_digest, "its digest does not match"),
    (_foreign_version, "another rmc version"), (_foreign_key, "another rmc version or other inputs"),
    (_unknown_region, "names what the mission does not have"), (_stale, "do not make the mission realizable"),
])
def test_a_damaged_foreign_or_stale_entry_is_ignored_with_a_warning_and_revised_again(tmp_path, damage, reason):
    cache = tmp_path / "cache"
    code, out, _ = run("check", str(CORRIDOR), "--json", "--cache", str(cache))
    assert code == 0
    expected = json.loads(out)["revision_sentences"]
    path, doc = _entry(cache)
    damage(path, doc)
    code, out, err = run("check", str(CORRIDOR), "--json", "--cache", str(cache))
    assert code == 0, err
    assert "warning: ignored the cache entry" in err and reason in err, err
    summary = json.loads(out)
    assert summary["revision_reused"] is False and summary["revision_sentences"] == expected
    assert Cache(cache).load(path.stem, Pipeline(CORRIDOR).front.spec) is not None    # written anew


def test_a_cache_folder_that_cannot_be_written_is_a_warning_not_an_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder", encoding="utf-8")
    code, out, err = run("check", str(CORRIDOR), "--json", "--cache", str(blocker / "cache"))
    assert code == 0 and "warning: the revision was not kept in the cache" in err, err
    assert json.loads(out)["realizable"] is True


def test_a_record_reads_back_as_it_was_written():
    pipeline = Pipeline(CORRIDOR)
    revision = pipeline.revision()
    record = Record.of(revision)
    assert Record.from_json(json.loads(json.dumps(record.to_json())), pipeline.front.spec) == record
