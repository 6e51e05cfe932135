"""The stage cache: results of the revision (Algorithm 1) kept on disk between commands.

An entry is a JSON file `<folder>/revision/<key>.json`. Its key is a digest of what the revision
depends on: rmc's version, the spec after the passes (its formulas and motion, without provenance, so a
comment added to the mission or another working folder does not change it) and the options of the
revision. An entry holds the kept, pruned and rejected assumptions, the iteration count, the forbidden
fraction and a digest of its own payload. Reading never trusts an entry: a file that is not valid JSON,
names another key, format or version, fails its digest, or names robots, regions or inputs the spec does
not have is ignored with a warning; a revision read back is solved again before it is used
(`revise.replay`), and a stale one is ignored the same way.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .. import __version__
from .ir import Spec
from .revision.revise import Assumption, Forbidden, MotionState, Revision

FORMAT = "rmc-cache"
VERSION = 1
ENV_FOLDER = "RMC_CACHE_DIR"

Warn = Callable[[str], None]


def default_folder() -> Path:
    """`$RMC_CACHE_DIR`, else `$XDG_CACHE_HOME/rmc`, else `~/.cache/rmc`."""
    if os.environ.get(ENV_FOLDER):
        return Path(os.environ[ENV_FOLDER])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "rmc"


def _digest(value) -> str:
    return hashlib.sha256(json.dumps(value, sort_keys=True, separators=(",", ":")).encode("utf-8")).hexdigest()


def revision_key(spec: Spec, options: dict) -> str:
    """The key of a revision of `spec` (after the passes) under the revision's `options`."""
    from .printers.json import spec_to_json

    doc = spec_to_json(spec)
    for section, _formulas in spec.sections():
        doc[section] = [f["formula"] for f in doc[section]]
    return _digest({"rmc": __version__, "stage": "revision", "spec": doc, "options": options})


# ------------------------------------------------------------------------------------ (de)serialization

def _assumption_to_json(a: Assumption) -> dict:
    return {"kind": a.kind, "blocked": a.blocked, "concerns": list(a.concerns), "goals": list(a.goals),
            "iteration": a.iteration, "map_regions": list(a.map_regions),
            "context": [[robot, list(regions)] for robot, regions in a.context],
            "robots": [{"robot": s.robot, "region": s.region, "target": s.target, "remembers": s.remembers,
                        "carried": s.carried} for s in a.robots]}


class _Invalid(Exception):
    pass


def _assumption_from_json(doc: dict, spec: Spec) -> Assumption:
    """An assumption read back, checked against the names of `spec`."""
    m = spec.motion
    robots = {r.name for r in m.robots}
    inputs = {r.blocked for r in m.robots if r.blocked} | {p.blocked for p in m.pairs}
    regions = set(m.regions)
    states = tuple(MotionState(str(s["robot"]), str(s["region"]), None if s["target"] is None else str(s["target"]),
                               bool(s["remembers"]), bool(s["carried"])) for s in doc["robots"])
    a = Assumption(str(doc["kind"]), str(doc["blocked"]), states, tuple(map(str, doc["concerns"])),
                   tuple(int(j) for j in doc["goals"]), int(doc["iteration"]),
                   tuple((str(robot), tuple(map(str, names))) for robot, names in doc["context"]),
                   tuple(map(str, doc["map_regions"])))
    named = [s.robot for s in a.robots] + list(a.concerns) + [robot for robot, _ in a.context]
    places = [s.region for s in a.robots] + [s.target for s in a.robots if s.target is not None]
    places += [g for _, names in a.context for g in names]
    if (a.kind not in ("never", "again") or a.blocked not in inputs or not a.robots
            or not set(named) <= robots or not set(places) <= regions
            or not all(0 <= j < len(spec.sys_liveness) for j in a.goals)):
        raise _Invalid(f"an assumption names what the mission does not have: {doc}")
    return a


@dataclass(frozen=True)
class Record:
    """A revision as kept in the cache: enough to replay it (`revise.replay`)."""

    realizable_before: bool
    iterations: int
    assumptions: tuple[Assumption, ...]
    pruned: tuple[Assumption, ...]
    rejected: tuple[tuple[Assumption, str], ...]
    forbidden: Forbidden | None

    @classmethod
    def of(cls, revision: Revision) -> "Record":
        return cls(revision.realizable_before, revision.iterations, revision.assumptions, revision.pruned,
                   revision.rejected, revision.forbidden)

    def to_json(self) -> dict:
        f = self.forbidden
        return {"realizable_before": self.realizable_before, "iterations": self.iterations,
                "assumptions": [_assumption_to_json(a) for a in self.assumptions],
                "pruned": [_assumption_to_json(a) for a in self.pruned],
                "rejected": [[_assumption_to_json(a), why] for a, why in self.rejected],
                "forbidden": None if f is None else {"fraction": f.fraction, "pairs": f.pairs, "touched": f.touched}}

    @classmethod
    def from_json(cls, doc: dict, spec: Spec) -> "Record":
        f = doc["forbidden"]
        return cls(bool(doc["realizable_before"]), int(doc["iterations"]),
                   tuple(_assumption_from_json(a, spec) for a in doc["assumptions"]),
                   tuple(_assumption_from_json(a, spec) for a in doc["pruned"]),
                   tuple((_assumption_from_json(a, spec), str(why)) for a, why in doc["rejected"]),
                   None if f is None else Forbidden(float(f["fraction"]), int(f["pairs"]), int(f["touched"])))


# ------------------------------------------------------------------------------------ the folder

class Cache:
    """A cache folder. Problems reading or writing it are warnings (`warn`), never errors: the work is
    then done, or its result kept, as without a cache."""

    def __init__(self, folder: str | Path | None = None, warn: Warn = lambda _m: None):
        self.folder = Path(folder) if folder is not None else default_folder()
        self.warn = warn

    def path(self, key: str) -> Path:
        return self.folder / "revision" / f"{key}.json"

    def load(self, key: str, spec: Spec) -> Record | None:
        """The record kept under `key`, validated against `spec`; None (with a warning when an entry was
        there but unusable) otherwise."""
        path = self.path(key)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return None
        except (OSError, UnicodeDecodeError) as exc:
            self.warn(f"ignored the cache entry `{path}`: it cannot be read ({exc})")
            return None
        try:
            doc = json.loads(text)
            if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("version") != VERSION:
                raise _Invalid("it is not an rmc cache entry of this format")
            if doc.get("rmc") != __version__ or doc.get("key") != key:
                raise _Invalid("it was written for another rmc version or other inputs")
            if doc.get("sha256") != _digest(doc.get("payload")):
                raise _Invalid("its digest does not match its content")
            return Record.from_json(doc["payload"], spec)
        except (_Invalid, ValueError, KeyError, TypeError, AttributeError) as exc:
            self.warn(f"ignored the cache entry `{path}`: {exc if isinstance(exc, _Invalid) else 'it is damaged'}")
            return None

    def store(self, key: str, record: Record) -> Path | None:
        """Keep `record` under `key` (written whole or not at all); None when the folder cannot be written."""
        payload = record.to_json()
        doc = {"format": FORMAT, "version": VERSION, "rmc": __version__, "key": key, "payload": payload,
               "sha256": _digest(payload)}
        path = self.path(key)
        tmp = None
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=".entry-", dir=path.parent)
            with os.fdopen(fd, "w", encoding="utf-8") as out:
                json.dump(doc, out, sort_keys=True)
            os.replace(tmp, path)
        except OSError as exc:
            if tmp is not None:
                Path(tmp).unlink(missing_ok=True)
            self.warn(f"the revision was not kept in the cache `{self.folder}`: {exc.strerror or exc}")
            return None
        return path

    def discard(self, key: str) -> None:
        try:
            self.path(key).unlink()
        except OSError:
            pass
