"""What a controller package carries is checked before it is used: hashes, bounded reads, typed fields.

A package is data read at import (`rmc.runtime.controller.Package.load`) from files anyone may have
edited or damaged. `data/manifest.json` lists the sha256 of every other data file, of the
generated `__init__.py` and `__main__.py` and of the package's copy of the runtime (`RUNTIME_FILES`);
`Package.load` checks the data files' hashes first, then
reads every document field by field with the helpers here (never `assert`: checks must hold under
`python -O`), inflating compressed arrays only up to the size their header implies. A field that
is not what this runtime wrote raises `DataError`, whose message names the field; the loader
prefixes the file. `verify` runs every check on a package and also reports edited code.

>>> number(0.5, "planner.tau", positive=True)
0.5
>>> number(float("nan"), "planner.tau")
Traceback (most recent call last):
...
rmc.runtime.integrity.DataError: `planner.tau` = nan is not a finite number
>>> integer(99, "initial[0]", 0, 12, "is not a state (the automaton has 12)")
Traceback (most recent call last):
...
rmc.runtime.integrity.DataError: `initial[0]` = 99 is not a state (the automaton has 12)
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import json
import math
import os
import stat
import zlib
from pathlib import Path
from typing import Any, Iterable

MANIFEST = "manifest.json"
DATA_FILES = ("assumptions.json", "automaton.json", "models.json", "workspace.json")
CODE_FILES = ("__init__.py", "__main__.py")
# A package carries its own copy of the runtime (rmc.runtime and rmc.stdlib, under `_rmc/` beside
# `data/`), so that it installs with numpy and scipy alone; `code` lists their sha256 too.
RUNTIME = "_rmc"
RUNTIME_FILES = tuple(f"{RUNTIME}/{name}" for name in (
    "__init__.py", "runtime/__init__.py", "runtime/agents.py", "runtime/automaton.py", "runtime/controller.py",
    "runtime/data/tracking_errors.json", "runtime/deadlock.py", "runtime/geometry/__init__.py",
    "runtime/geometry/base.py", "runtime/geometry/measures.py", "runtime/geometry/planar.py",
    "runtime/geometry/queries.py", "runtime/geometry/sampled.py", "runtime/geometry/shapes.py",
    "runtime/geometry/solid.py", "runtime/integrity.py", "runtime/iris.py", "runtime/models.py",
    "runtime/monitor.py", "runtime/navigable.py", "runtime/planner.py", "runtime/qp.py", "runtime/record.py",
    "runtime/simulator/__init__.py", "runtime/simulator/cli.py", "runtime/simulator/figures.py",
    "runtime/simulator/metrics.py", "runtime/simulator/obstacles.py", "runtime/simulator/settings.py",
    "runtime/simulator/world.py", "runtime/tracking.py", "runtime/waypoints.py", "runtime/workspace.py",
    "stdlib/__init__.py", "stdlib/models.json"))
MAX_FILE_BYTES = 128 * 2**20      # no data file of a package this runtime writes comes near
MAX_ARRAY_BYTES = 128 * 2**20     # one inflated array of the automaton
MAX_ITEMS = 1_000_000             # entries of one list of a document
MAX_TEXT = 1_000_000              # characters of one string of a document


class DataError(ValueError):
    """A field of a package's data that this runtime cannot use; the message names the field."""


def show(value: Any) -> str:
    """A short, one-line rendering of a value for a message."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def at(where: str, key: str | int) -> str:
    """The name of a field inside `where`: `robots[0].model`."""
    if isinstance(key, int):
        return f"{where}[{key}]"
    return f"{where}.{key}" if where else key


# ------------------------------------------------------------------------------ typed fields

def obj(value: Any, where: str, required: Iterable[str] = (), optional: Iterable[str] = ()) -> dict[str, Any]:
    """An object with these keys (each required one present, none unknown)."""
    if not isinstance(value, dict):
        raise DataError(f"`{where or 'the document'}` = {show(value)} is not an object")
    required = tuple(required)
    missing = [k for k in required if k not in value]
    if missing:
        raise DataError(f"`{at(where, missing[0])}` is missing")
    known = set(required) | set(optional)
    unknown = sorted(str(k) for k in value if k not in known)
    if known and unknown:
        raise DataError(f"`{at(where, unknown[0])}` is not a field this runtime knows")
    return value


def array(value: Any, where: str, length: int | None = None, max_length: int = MAX_ITEMS) -> list[Any]:
    if not isinstance(value, list):
        raise DataError(f"`{where}` = {show(value)} is not a list")
    if length is not None and len(value) != length:
        raise DataError(f"`{where}` has {len(value)} entries, not {length}")
    if len(value) > max_length:
        raise DataError(f"`{where}` has {len(value)} entries, more than {max_length}")
    return value


def integer(value: Any, where: str, lo: int | None = None, hi: int | None = None, why: str = "") -> int:
    """An integer in [lo, hi) (either bound may be None)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise DataError(f"`{where}` = {show(value)} is not an integer")
    if (lo is not None and value < lo) or (hi is not None and value >= hi):
        if not why:
            why = (f"is not below {hi}" if lo is None else f"is below {lo}" if hi is None or value < lo
                   else f"is not in {lo}..{hi - 1}")
        raise DataError(f"`{where}` = {show(value)} {why}")
    return value


def number(value: Any, where: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    """A finite number (an integer or a float, never a Boolean)."""
    if isinstance(value, NonFinite):
        raise DataError(f"`{where}` = {show(value)} is not a finite number")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DataError(f"`{where}` = {show(value)} is not a number")
    try:
        x = float(value)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x):
        raise DataError(f"`{where}` = {show(value)} is not a finite number")
    if positive and not x > 0:
        raise DataError(f"`{where}` = {show(value)} is not positive")
    if nonnegative and not x >= 0:
        raise DataError(f"`{where}` = {show(value)} is negative")
    return x


def string(value: Any, where: str, max_length: int = MAX_TEXT) -> str:
    if not isinstance(value, str):
        raise DataError(f"`{where}` = {show(value)} is not a string")
    if len(value) > max_length:
        raise DataError(f"`{where}` has {len(value)} characters, more than {max_length}")
    return value


def boolean(value: Any, where: str) -> bool:
    if not isinstance(value, bool):
        raise DataError(f"`{where}` = {show(value)} is not true or false")
    return value


def choice(value: Any, where: str, options: Iterable[Any]) -> Any:
    options = tuple(options)
    if isinstance(value, bool) or value not in options:
        raise DataError(f"`{where}` = {show(value)} is not one of {', '.join(map(show, options))}")
    return value


def unique(names: Iterable[str], where: str) -> None:
    seen: set[str] = set()
    for i, name in enumerate(names):
        if name in seen:
            raise DataError(f"`{at(where, i)}` = {show(name)} appears twice")
        seen.add(name)


# ------------------------------------------------------------------------------ files

def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def read_bytes(path: Path, limit: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of a regular file of at most `limit` bytes (OSError or DataError otherwise)."""
    info = os.stat(path)
    if not stat.S_ISREG(info.st_mode):
        raise DataError(f"`{path.name}` is not a regular file")
    with open(path, "rb") as f:
        data = f.read(limit + 1)
    if len(data) > limit:
        raise DataError(f"`{path.name}` is larger than {limit} bytes")
    return data


class NonFinite:
    """What `NaN`, `Infinity` or `-Infinity` in a document (JSON has none of them) reads as: no number,
    so the check of the field that holds it names it."""

    def __init__(self, token: str):
        self.token = token

    def __repr__(self) -> str:
        return self.token


def parse_json(data: bytes) -> Any:
    """A JSON document from UTF-8 bytes (`NaN` and `Infinity` read as `NonFinite`)."""
    try:
        return json.loads(data.decode("utf-8"), parse_constant=NonFinite)
    except UnicodeDecodeError as exc:
        raise DataError(f"the file is not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except RecursionError:
        raise DataError("the file nests too deeply to be read") from None
    except ValueError as exc:
        raise DataError(f"the file is not JSON ({exc})") from None


def inflate(text: Any, nbytes: int, where: str) -> bytes:
    """Exactly `nbytes` bytes from base64 of a zlib stream, never inflating more than that (a stream
    that would inflate to more, or to less, is rejected, and so is text too long for `nbytes`)."""
    if not isinstance(text, str):
        raise DataError(f"`{where}` = {show(text)} is not a string")
    # zlib never grows data by more than 5 bytes per 16 KB block plus a few bytes of header
    longest = 4 * ((nbytes + nbytes // 1000 + 64 + 2) // 3)
    if len(text) > longest:
        raise DataError(f"`{where}` holds {len(text)} characters of base64, more than {nbytes} bytes compress to")
    try:
        raw = base64.b64decode(text, validate=True)
    except (binascii.Error, ValueError):
        raise DataError(f"`{where}` is not base64 text") from None
    stream = zlib.decompressobj()
    try:
        out = stream.decompress(raw, max(nbytes, 1))
        if len(out) == nbytes and stream.unconsumed_tail and stream.decompress(stream.unconsumed_tail, 1):
            raise DataError(f"`{where}` inflates to more than the {nbytes} bytes expected")
        if len(out) != nbytes:
            raise DataError(f"`{where}` inflates to {'more' if len(out) > nbytes else 'fewer'} than the "
                            f"{nbytes} bytes expected")
    except zlib.error as exc:
        raise DataError(f"`{where}` is not a zlib stream ({exc})") from None
    if not stream.eof:
        raise DataError(f"`{where}` is a truncated zlib stream")
    if stream.unused_data:
        raise DataError(f"`{where}` has data after its zlib stream")
    return out


def read_listed(data: Path, name: str, manifest: dict[str, Any]) -> bytes:
    """The bytes of the data file `name` of a package, checked against its sha256 in the manifest."""
    files = obj(manifest.get("files"), "files", DATA_FILES)
    expected = _sha256(files[name], at("files", name))
    try:
        content = read_bytes(data / name)
    except FileNotFoundError:
        raise DataError("the file is missing (the manifest lists it in `files`)") from None
    except OSError as exc:
        raise DataError(f"the file cannot be read ({exc.strerror})") from None
    if digest(content) != expected:
        raise DataError(f"the file does not match its sha256 in `files.{name}` of the manifest: it was changed "
                        "or damaged (compile the mission again)")
    return content


def _sha256(value: Any, where: str) -> str:
    text = string(value, where, 64)
    if len(text) != 64 or any(c not in "0123456789abcdef" for c in text):
        raise DataError(f"`{where}` = {show(value)} is not a sha256 in hexadecimal")
    return text


# ------------------------------------------------------------------------------ the manifest

MANIFEST_FIELDS = ("format", "version", "rmc_version", "mission", "package", "source", "map", "passes", "options",
                   "robots", "pairs", "sensors", "dynamic_obstacles", "planner", "sensing", "revisions",
                   "automaton", "files", "code")
ROBOT_FIELDS = ("name", "model", "start", "region", "target", "blocked", "memory", "sensors", "actions")
_POSITIVE = {"tau", "epsilon", "dt", "speed_fraction", "dwell", "distance"}   # of the planner and sensing


def check_manifest(doc: Any, automaton: Any, workspace: Any, workspace_sha256: str) -> None:
    """Every field of a package's manifest, against its automaton and workspace: the robots' models,
    the variables each robot's region, target, sensors, actions and deadlock inputs name (present in
    the automaton, of the right owner and kind; together exactly the automaton's inputs), the map,
    the automaton's sizes, the planner's and the sensing's settings (known keys, finite numbers)."""
    from dataclasses import fields

    from ..stdlib import CONTROLLERS, RobotModel
    from .deadlock import SensingSettings
    from .planner import Settings      # here: the planner imports modules that import this one

    obj(doc, "", MANIFEST_FIELDS)
    for key in ("rmc_version", "mission", "package"):
        string(doc[key], key, 1000)
    source = obj(doc["source"], "source", ("file", "sha256"))
    string(source["file"], "source.file", 10_000)
    _sha256(source["sha256"], "source.sha256")
    m = obj(doc["map"], "map", ("name", "dimension", "sha256"))
    if m["name"] != workspace.name:
        raise DataError(f"`map.name` = {show(m['name'])}, but the workspace is map `{workspace.name}`")
    if m["dimension"] != workspace.dimension:
        raise DataError(f"`map.dimension` = {show(m['dimension'])}, but the workspace is {workspace.dimension}D")
    if _sha256(m["sha256"], "map.sha256") != workspace_sha256:
        raise DataError("`map.sha256` is not the sha256 of the workspace")
    for key in ("passes", "revisions"):
        for i, x in enumerate(array(doc[key], key)):
            string(x, at(key, i))
    options = obj(doc["options"], "options", (), ("deadlock_resolution", "baseline", "robotics_init", "dead_end_wait", "detour"))
    for key in ("deadlock_resolution", "robotics_init", "dead_end_wait", "detour"):
        if key in options:
            boolean(options[key], at("options", key))
    if options.get("baseline") is not None:
        string(options["baseline"], "options.baseline", 100)
    boolean(doc["dynamic_obstacles"], "dynamic_obstacles")
    stats = obj(doc["automaton"], "automaton", ("states", "transitions", "recovery"), ("recovery_edges",))
    for key, actual in (("states", len(automaton)), ("transitions", automaton.edges), ("recovery", automaton.recovery)):
        if stats[key] != actual or isinstance(stats[key], bool) != isinstance(actual, bool):
            raise DataError(f"`automaton.{key}` = {show(stats[key])}, but the automaton has {show(actual)}")
    if "recovery_edges" in stats:
        integer(stats["recovery_edges"], "automaton.recovery_edges", 0, automaton.edges + 1)
    files = obj(doc["files"], "files", DATA_FILES)
    for name in DATA_FILES:
        _sha256(files[name], at("files", name))
    code = obj(doc["code"], "code", CODE_FILES, RUNTIME_FILES)
    for name in code:
        _sha256(code[name], at("code", name))

    variables = {v.name: v for v in automaton.variables}
    regions = set(workspace.region_names)
    covered: set[str] = set()

    def variable(value: Any, where: str, owner: str, boolean_: bool, *, input_: bool = True) -> str:
        name = string(value, where, 1000)
        v = variables.get(name)
        if v is None:
            raise DataError(f"`{where}` = {show(name)} is not a variable of the automaton")
        if v.owner != owner:
            raise DataError(f"`{where}`: `{name}` is {'an input' if v.owner == 'env' else 'an output'} of the "
                            f"automaton, not {'an input' if owner == 'env' else 'an output'}")
        if boolean_ != (v.domain is None):
            raise DataError(f"`{where}`: `{name}` is {'Boolean' if v.domain is None else 'an enumeration'}, "
                            f"not {'Boolean' if boolean_ else 'an enumeration'}")
        if not boolean_:
            outside = [x for x in v.domain if x not in regions]
            if outside:
                raise DataError(f"`{where}`: `{name}` takes the value {show(outside[0])}, which is not a region "
                                f"of map `{workspace.name}`")
        if input_:
            covered.add(name)
        return name

    model_fields = tuple(f.name for f in fields(RobotModel))
    robots = array(doc["robots"], "robots")
    if not robots:
        raise DataError("`robots` is empty: the package has no robot")
    for i, r in enumerate(robots):
        where = at("robots", i)
        obj(r, where, ROBOT_FIELDS)
        string(r["name"], at(where, "name"), 1000)
        model = obj(r["model"], at(where, "model"), model_fields)
        here = at(where, "model")
        string(model["name"], at(here, "name"), 1000)
        string(model["description"], at(here, "description"), 10_000)
        string(model["base"], at(here, "base"), 1000)
        choice(model["dimension"], at(here, "dimension"), (2, 3))
        choice(model["controller"], at(here, "controller"), CONTROLLERS)
        for key in ("radius", "height", "max_speed", "max_acceleration"):
            number(model[key], at(here, key), positive=True)
        if r["start"] is not None and r["start"] not in regions:
            raise DataError(f"`{at(where, 'start')}` = {show(r['start'])} is not a region of map `{workspace.name}`")
        variable(r["region"], at(where, "region"), "env", False)
        variable(r["target"], at(where, "target"), "sys", False, input_=False)
        if r["blocked"] is not None:
            variable(r["blocked"], at(where, "blocked"), "env", True)
        for j, name in enumerate(array(r["memory"], at(where, "memory"))):
            if string(name, at(at(where, "memory"), j), 1000) not in variables:
                raise DataError(f"`{at(at(where, 'memory'), j)}` = {show(name)} is not a variable of the automaton")
        names = []
        for j, s in enumerate(array(r["sensors"], at(where, "sensors"))):
            here = at(at(where, "sensors"), j)
            name, var = array(s, here, 2)
            names.append(string(name, at(here, 0), 1000))
            variable(var, at(here, 1), "env", True)
        unique(names, at(where, "sensors"))
        names = []
        for j, a in enumerate(array(r["actions"], at(where, "actions"))):
            here = at(at(where, "actions"), j)
            name, on, done = array(a, here, 3)
            names.append(string(name, at(here, 0), 1000))
            variable(on, at(here, 1), "sys", True, input_=False)
            variable(done, at(here, 2), "env", True)
        unique(names, at(where, "actions"))
    unique([r["name"] for r in robots], "robots")
    robot_names = {r["name"] for r in robots}
    for i, p in enumerate(array(doc["pairs"], "pairs")):
        here = at("pairs", i)
        first, second, blocked = array(p, here, 3)
        for k, name in ((0, first), (1, second)):
            if name not in robot_names:
                raise DataError(f"`{at(here, k)}` = {show(name)} is not a robot of the package")
        variable(blocked, at(here, 2), "env", True)
    names = []
    for i, s in enumerate(array(doc["sensors"], "sensors")):
        name, var = array(s, at("sensors", i), 2)
        names.append(string(name, at(at("sensors", i), 0), 1000))
        variable(var, at(at("sensors", i), 1), "env", True)
    unique(names, "sensors")
    unobserved = [v.name for v in automaton.variables if v.owner == "env" and v.name not in covered]
    if unobserved:
        raise DataError(f"the automaton's input `{unobserved[0]}` is none of the robots' regions, sensors, action "
                        "completions or deadlock inputs: the controller could not observe it")

    for key, cls in (("planner", Settings), ("sensing", SensingSettings)):
        settings = obj(doc[key], key, (), tuple(f.name for f in fields(cls)))
        for name, value in settings.items():
            here = at(key, name)
            if name == "seed":
                integer(value, here, 0, 2**32)
            elif name == "local_extent" and value is None:
                continue
            else:
                number(value, here, positive=name in _POSITIVE or name == "local_extent", nonnegative=True)


# ------------------------------------------------------------------------------ verify

def verify(path: str | Path) -> list[str]:
    """Every problem of a package (given as its data directory, import package or project folder),
    one sentence each; empty when the package is exactly what its manifest says. Beyond what import
    checks (hashes of the data files, every field), it reports edited code (`__init__.py`, `__main__.py`,
    the copy of the runtime), files in `data/` or in the copy that the manifest does not list, and a
    package of another rmc version."""
    from .. import __version__
    from .controller import ControllerError, Package, data_directory, read_manifest

    try:
        data = data_directory(path)
    except ControllerError as exc:
        return [str(exc)]
    problems: list[str] = []
    try:
        manifest = read_manifest(data)
        files = obj(manifest.get("files"), "files", DATA_FILES)
        code = obj(manifest.get("code"), "code", CODE_FILES, RUNTIME_FILES)
    except (OSError, DataError) as exc:
        return [f"{data / MANIFEST}: {exc}"]
    for name in DATA_FILES:
        try:
            content = read_bytes(data / name)
        except (OSError, DataError) as exc:
            problems.append(f"{data / name}: cannot be read ({exc})")
            continue
        if digest(content) != files[name]:
            problems.append(f"{data / name}: does not match its sha256 in the manifest (changed or damaged)")
    damaged = bool(problems)
    for name in sorted(code, key=lambda n: (n not in CODE_FILES, n)):
        file = data.parent / name
        try:
            content = read_bytes(file)
        except (OSError, DataError) as exc:
            problems.append(f"{file}: cannot be read ({exc})")
            continue
        if digest(content) != code[name]:
            problems.append(f"{file}: was edited (it is not the code rmc generated for this package)")
    extra = sorted(p.name for p in data.iterdir() if p.name not in DATA_FILES + (MANIFEST,))
    problems += [f"{data / name}: is not a file of this package (the manifest does not list it)" for name in extra]
    problems += [f"{data.parent / name}: is not a file of this package (the manifest does not list it)"
                 for name in _runtime_copy(data.parent) if name not in code]
    if manifest.get("rmc_version") != __version__:
        problems.append(f"{data / MANIFEST}: the package was generated by rmc {show(manifest.get('rmc_version'))}, "
                        f"this is rmc {__version__}")
    if not damaged:
        try:
            Package.load(data)
        except ControllerError as exc:
            problems.append(str(exc))
    return problems


def _runtime_copy(package: Path) -> list[str]:
    """The files of a package's copy of the runtime, relative to the package (compiled bytecode left out:
    Python writes it there on import)."""
    root = package / RUNTIME
    if not root.is_dir() or root.is_symlink():
        return []
    return sorted(p.relative_to(package).as_posix() for p in root.rglob("*")
                  if not p.is_dir() and "__pycache__" not in p.parts and p.suffix != ".pyc")
