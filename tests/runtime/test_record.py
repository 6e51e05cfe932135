"""Runs recorded as MCAP (`rmc simulate --record`, `rmc.runtime.record`) and read back: the file read
with the mcap reader itself, its message counts, the run drawn from the recording alone, and bad
files and options as diagnostics."""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import sys

import numpy as np
import pytest

from rmc.compiler.cli import main
from conftest import EXAMPLES, REPO

pytest.importorskip("mcap")


@pytest.fixture(scope="module")
def ring5(tmp_path_factory):
    """The ring5 package and one run of it, recorded: (package, result, recording path)."""
    from rmc.runtime.simulator import simulate

    out = tmp_path_factory.mktemp("ring5")
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["compile", str(EXAMPLES / "ring5" / "ring5.rml"), "-o", str(out), "--json"]) == 0
    package = out / "ring5_controller" / "ring5_controller"
    path = out / "run.mcap"
    result = simulate(package, seed=1, duration=40.0, obstacles=2, kind="constant", record=path)
    assert result.events, "a run with a deadlock in it"
    return package, result, path


def test_the_recording_holds_every_step_as_json_with_json_schemas(ring5):
    from mcap.reader import make_reader

    _package, result, path = ring5
    steps = result.metrics["steps"] + 1
    counts, schemas = {}, {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
            body = json.loads(message.data)
            spec = schemas.setdefault(channel.topic, json.loads(schema.data))
            assert set(spec["required"]) <= set(body), (channel.topic, sorted(body))
    expected = {"/rmc/run": 1, "/rmc/observation": steps, "/rmc/command": steps, "/rmc/strategy": steps,
                "/rmc/metrics": 1}
    if result.events:
        expected["/rmc/deadlock"] = len(result.events)
    if result.violations:
        expected["/rmc/violation"] = len(result.violations)
    assert counts == expected


def test_the_run_read_back_is_the_run_simulated(ring5):
    from rmc.runtime.record import read, result_of

    _package, result, path = ring5
    recording = read(path)
    back = result_of(recording)
    assert np.array_equal(back.times, result.times)
    for name, positions in result.robots.items():
        assert np.allclose(back.robots[name], positions, rtol=0, atol=1e-12)
    assert back.regions == result.regions and back.targets == result.targets
    assert len(back.obstacles) == len(result.obstacles) == 2
    for mine, theirs in zip(back.obstacles, result.obstacles):
        assert np.allclose(mine, theirs, rtol=0, atol=1e-12)
    assert back.metrics == json.loads(json.dumps(result.metrics))
    assert recording.run["mission"] == "ring5" and [r["name"] for r in recording.run["robots"]] == ["rob1", "rob2"]
    assert back.package.workspace.to_json() == result.package.workspace.to_json()


def test_rmc_replay_draws_the_run_from_the_recording_alone(ring5, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    _package, result, path = ring5
    moved = tmp_path / "elsewhere.mcap"
    moved.write_bytes(path.read_bytes())       # no package beside it
    out, gif = tmp_path / "replay.png", tmp_path / "replay.gif"
    assert main(["replay", str(moved), "--plot", str(out), "--animate", str(gif), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert out.stat().st_size > 10_000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a") and summary["animation"] == str(gif)
    assert summary["messages"]["/rmc/observation"] == result.metrics["steps"] + 1
    assert summary["mission"] == "ring5" and summary["plot"] == str(out)


def test_a_file_that_is_no_recording_is_a_diagnostic(tmp_path, capsys):
    not_mcap = tmp_path / "run.mcap"
    not_mcap.write_text("not a recording\n")
    assert main(["replay", str(not_mcap)]) == 1
    err = capsys.readouterr().err
    assert "E1003" in err and "not a readable MCAP recording" in err and "Traceback" not in err
    assert main(["replay", str(tmp_path / "missing.mcap")]) == 1
    assert "E1003" in capsys.readouterr().err


def test_a_recording_of_another_format_or_a_newer_version_is_refused(tmp_path):
    from rmc.runtime import record

    for run, why in (({"format": "other"}, "not a recording of an rmc run"),
                     ({"format": record.FORMAT, "version": record.VERSION + 1}, "of version")):
        path = tmp_path / f"{why.split()[-1]}.mcap"
        with record.Recorder(path) as r:
            r.write("/rmc/run", 0.0, run)
        with pytest.raises(record.RecordingError, match=why):
            record.read(path)


def test_record_takes_an_mcap_file_in_a_folder_that_exists(ring5, tmp_path, capsys):
    package, _result, _path = ring5
    for target, why in ((tmp_path / "run.json", "write .mcap"), (tmp_path / "no" / "run.mcap", "no folder")):
        assert main(["simulate", str(package.parent), "--duration", "1", "--record", str(target)]) == 1
        err = capsys.readouterr().err
        assert "E1001" in err and why in err, err
        assert not target.exists()


def test_the_controller_and_an_unrecorded_run_never_import_mcap(ring5):
    package, _result, _path = ring5
    code = ("import sys\n"
            "from rmc.runtime.simulator import simulate\n"
            f"simulate({str(package)!r}, duration=1.0)\n"
            "assert 'mcap' not in sys.modules and 'rmc.runtime.record' not in sys.modules, "
            "sorted(m for m in sys.modules if 'mcap' in m or m.endswith('record'))\n")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=REPO.parent)
