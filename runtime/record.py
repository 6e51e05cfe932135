"""Runs recorded as MCAP: what the controller saw and answered at every step, as JSON messages with
JSON schemas (docs/controller.md, "Recording"), and a recording read back.

MCAP (the `mcap` package; opened by Foxglove and other viewers) enters the project only here, and
only when a run is recorded or read: the controller never imports this module. Every message is one
JSON object, UTF-8, keys sorted; its log time is the run's time in nanoseconds. Topics (`TOPICS`):

- `/rmc/run` (once, first): the format and its version, the mission, the seed, the planning period,
  the robots (name, model, radius, half height), the dynamic obstacles' radius, and the map as the
  package carries it (`Workspace.to_json`), so that a recording is drawn without its package;
- `/rmc/observation` (every step): each robot's position, velocity, heading, sensors and completed
  actions, every obstacle in view (position, velocity, radius) and the global sensors;
- `/rmc/command` (every step): each robot's reference velocity, region, target, waypoint, actions,
  the planner's status and, when braking, why;
- `/rmc/strategy` (every step): the automaton's state, the goal it pursues, whether it stepped;
- `/rmc/deadlock` (one per sensed deadlock, at its time), `/rmc/violation` (one per assumption the
  environment broke), `/rmc/metrics` (once, last): the simulator's metrics.

The format is versioned (`VERSION`); a reader refuses another format or a newer version.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np

FORMAT = "rmc.run"
VERSION = 1

_NUMBERS = {"type": "array", "items": {"type": "number"}}
_FLAGS = {"type": "object", "additionalProperties": {"type": "boolean"}}
_TIME = {"type": "number", "description": "seconds since the start of the run"}


def _schema(title: str, properties: dict, required: Iterable[str] | None = None) -> dict:
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": title, "type": "object",
            "properties": properties, "required": sorted(required if required is not None else properties)}


TOPICS: dict[str, dict] = {
    "/rmc/run": _schema("rmc.Run", {
        "format": {"const": FORMAT}, "version": {"type": "integer"}, "mission": {"type": "string"},
        "seed": {"type": "integer"}, "dt": {"type": "number"},
        "robots": {"type": "array", "items": _schema("rmc.RobotInfo", {
            "name": {"type": "string"}, "model": {"type": "string"}, "radius": {"type": "number"},
            "half_height": {"type": "number"}})},
        "obstacle_radius": {"type": "number"}, "workspace": {"type": "object"}}),
    "/rmc/observation": _schema("rmc.Observation", {
        "t": _TIME,
        "robots": {"type": "object", "additionalProperties": _schema("rmc.RobotObservation", {
            "position": _NUMBERS, "velocity": _NUMBERS, "heading": {"type": "number"},
            "sensors": _FLAGS, "done": _FLAGS})},
        "obstacles": {"type": "array", "items": _schema("rmc.Obstacle", {
            "position": _NUMBERS, "velocity": _NUMBERS, "radius": {"type": "number"}})},
        "sensors": _FLAGS}),
    "/rmc/command": _schema("rmc.Commands", {
        "t": _TIME,
        "robots": {"type": "object", "additionalProperties": _schema("rmc.RobotCommand", {
            "velocity": _NUMBERS, "region": {"type": "string"}, "target": {"type": "string"},
            "waypoint": _NUMBERS, "actions": {"type": "array", "items": {"type": "string"}},
            "status": {"type": "string"}, "reason": {"type": "string"}})}}),
    "/rmc/strategy": _schema("rmc.StrategyStep", {
        "t": _TIME, "state": {"type": "integer"}, "goal": {"type": "integer"}, "stepped": {"type": "boolean"}}),
    "/rmc/deadlock": _schema("rmc.DeadlockEvent", {"time": _TIME, "robots": {"type": "array"}},
                             ("time", "robots")),
    "/rmc/violation": _schema("rmc.Violation", {"time": _TIME}, ("time",)),
    "/rmc/metrics": _schema("rmc.Metrics", {"seed": {"type": "integer"}, "steps": {"type": "integer"}},
                            ("seed", "steps")),
}


class RecordingError(Exception):
    """A file that is not a recording this runtime can read (the message says why)."""


def _plain(value: Any) -> Any:
    """A JSON value of numpy arrays, tuples and numbers (floats as Python floats)."""
    if isinstance(value, np.ndarray):
        return [_plain(x) for x in value.tolist()]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(x) for x in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


class Recorder:
    """Writes one run to an MCAP file: `write(topic, t, message)` for the topics of `TOPICS`, then
    `close()` (or use it as a context manager)."""

    def __init__(self, path: str | Path):
        from mcap.writer import Writer

        self.path = Path(path)
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file)
        self._writer.start(profile="", library=f"rmc {FORMAT} {VERSION}")
        self._channels: dict[str, int] = {}
        self._sequence = 0
        self.counts: dict[str, int] = {}

    def _channel(self, topic: str) -> int:
        channel = self._channels.get(topic)
        if channel is None:
            schema = TOPICS[topic]
            schema_id = self._writer.register_schema(schema["title"], "jsonschema",
                                                     json.dumps(schema, sort_keys=True).encode("utf-8"))
            channel = self._channels[topic] = self._writer.register_channel(topic, "json", schema_id)
        return channel

    def write(self, topic: str, t: float, message: dict) -> None:
        data = json.dumps(_plain(message), sort_keys=True, allow_nan=False).encode("utf-8")
        stamp = int(round(t * 1e9))
        self._sequence += 1
        self._writer.add_message(self._channel(topic), log_time=stamp, data=data, publish_time=stamp,
                                 sequence=self._sequence)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def close(self) -> None:
        if self._file.closed:
            return
        try:
            self._writer.finish()
        finally:
            self._file.close()

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass
class Recording:
    """A recording read back: the messages of each topic in time order, as (t, message) pairs."""

    path: Path
    messages: dict[str, list[tuple[float, dict]]] = field(default_factory=dict)

    def of(self, topic: str) -> list[dict]:
        return [m for _t, m in self.messages.get(topic, [])]

    @property
    def run(self) -> dict:
        return self.of("/rmc/run")[0]


def read(path: str | Path) -> Recording:
    """Every message of a recording (`RecordingError` for a file that is not one, of another format
    or of a newer version)."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    path = Path(path)
    out = Recording(path)
    try:
        with open(path, "rb") as f:
            for _schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
                if channel.message_encoding != "json":
                    raise RecordingError(f"`{path}`: topic {channel.topic} is not JSON")
                out.messages.setdefault(channel.topic, []).append(
                    (message.log_time / 1e9, json.loads(message.data.decode("utf-8"))))
    except (McapError, OSError, ValueError, UnicodeDecodeError) as exc:
        raise RecordingError(f"`{path}` is not a readable MCAP recording ({exc})") from None
    runs = out.of("/rmc/run")
    if len(runs) != 1 or not isinstance(runs[0], dict) or runs[0].get("format") != FORMAT:
        raise RecordingError(f"`{path}` is not a recording of an rmc run (no `/rmc/run` message of {FORMAT})")
    version = runs[0].get("version")
    if not isinstance(version, int) or version > VERSION:
        raise RecordingError(f"`{path}` is a recording of version {version!r}; this runtime reads up to {VERSION}")
    return out


class _Drawn:
    """What the figures read of a package (`figures.draw`): the map and the mission's name."""

    def __init__(self, run: dict):
        from .workspace import Workspace

        self.workspace = Workspace.from_json(run["workspace"])
        self.manifest = {"mission": run["mission"]}


def result_of(recording: Recording):
    """The run of a recording as the simulator's `Result` (trajectories, regions, targets, events,
    violations, metrics), with the map it was recorded on: what `figures.plot` draws."""
    from .simulator.world import Result

    run = recording.run
    observations = recording.messages.get("/rmc/observation", [])
    commands = recording.of("/rmc/command")
    if not observations or len(commands) != len(observations):
        raise RecordingError(f"`{recording.path}`: {len(observations)} observations and {len(commands)} "
                             "commands; a run records one of each per step")
    names = [r["name"] for r in run["robots"]]
    times = np.array([m["t"] for _t, m in observations])    # exact; log times are whole nanoseconds
    robots = {n: np.array([m["robots"][n]["position"] for _t, m in observations]) for n in names}
    count = max((len(m["obstacles"]) for _t, m in observations), default=0)
    obstacles = [np.array([m["obstacles"][j]["position"] for _t, m in observations if len(m["obstacles"]) > j])
                 for j in range(count)]
    metrics = (recording.of("/rmc/metrics") or [{"seed": run["seed"], "steps": len(times) - 1}])[-1]
    return Result(metrics, times, robots, obstacles, float(run["obstacle_radius"]),
                  {n: [c["robots"][n]["region"] for c in commands] for n in names},
                  {n: [c["robots"][n]["target"] for c in commands] for n in names},
                  recording.of("/rmc/deadlock"), recording.of("/rmc/violation"), [], _Drawn(run))
