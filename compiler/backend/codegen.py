"""Code generation (docs/controller.md): a pip-installable controller package for a compiled mission.

    <out>/<mission>_controller/              the project (pyproject.toml, README.md)
    <out>/<mission>_controller/<mission>_controller/
        __init__.py                          `Controller`, `simulate`, `manifest`
        __main__.py                          `python -m <mission>_controller simulate ...`
        data/manifest.json                   rmc version, source hashes, passes, robots, settings
        data/automaton.json                  the strategy (`rmc.runtime.automaton`, compact)
        data/workspace.json                  the map (`rmc.runtime.workspace`)
        data/assumptions.json                env assumptions for the runtime monitor
        data/models.json                     the robots' models: dynamics, their own tracking-error tables
        _rmc/                                a copy of rmc's runtime: runtime/*.py, stdlib/, their data

The package carries the runtime it runs on (`rmc.runtime` and `rmc.stdlib`, copied byte for byte
under `_rmc/`), so that it installs from its folder with numpy and scipy alone (`RUNTIME_REQUIREMENTS`);
importing it loads no compiler module, lark, dd, z3 or cvxpy. Every file is a function of the mission,
its map, the options and this rmc: no timestamps, no absolute paths, sorted keys. The manifest holds
the sha256 of every other data file, of the two Python files and of every file of the copy
(`rmc.runtime.integrity`).

Names and text from the mission (its file name, its name) reach the generated files only through
`repr` in Python, a TOML string escaper in `pyproject.toml`, and with control characters escaped in
docstrings and the README. The package's name is `<mission>_controller`, a Python identifier: a
mission name that is not one (a file stem such as `a-b` or `1abc`, without a `mission NAME` line) is
made one, with warning W0801 (`naming_warnings`). A name that is a Python keyword (`mission class`)
needs no change: `class_controller` is an identifier.

The project folder is built afresh in a temporary folder beside it and moved into place: nothing is
written through a link planted in the output folder, and no file of an earlier compile remains.
"""

from __future__ import annotations

import ast
import hashlib
import json
import keyword
import os
import re
import shutil
import stat
import tempfile
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from ... import __version__
from ...runtime import integrity, models as robot_models
from ...runtime.automaton import Automaton, Variable as AutomatonVariable
from ...runtime.controller import FORMAT, VERSION
from ...runtime.deadlock import SensingSettings
from ...runtime.planner import Settings
from ..diagnostics import Diagnostic, Label
from ..encoding import bit_names
from ..ir import ENV, Formula, Spec
from ..printers.json import expr_to_json
from ..synth.machine import node_arrays

IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")     # the `mission NAME` of RML, ASCII as in file names
MAX_NAME = 64                                            # characters of the mission's part of a package name
SUFFIX = "_controller"
RUNTIME_REQUIREMENTS = ("numpy>=1.26", "scipy>=1.11")   # what the runtime imports (rmc's own bounds)
ROOT = Path(__file__).resolve().parents[2]                # the `rmc` package, whose runtime a package copies


class PackageWriteError(Exception):
    """The package cannot be written where asked; the message names the path and what to do."""


def derive_package_name(mission: str) -> tuple[str, bool]:
    """The package's name for a mission's name, and whether the name had to be changed to make it
    a Python identifier (characters other than ASCII letters, digits and `_` become `_`, a leading
    digit gets `m_`, a name longer than `MAX_NAME` is cut and ends in a hash of the whole).

    >>> derive_package_name("example1"), derive_package_name("class")
    (('example1_controller', False), ('class_controller', False))
    >>> derive_package_name("a-b"), derive_package_name("1abc")
    (('a_b_controller', True), ('m_1abc_controller', True))
    """
    if IDENTIFIER.match(mission) and len(mission) <= MAX_NAME:
        name, changed = mission, False
    else:
        name = re.sub(r"[^A-Za-z0-9_]", "_", mission) or "m"
        if name[0].isdigit():
            name = "m_" + name
        if len(name) > MAX_NAME:
            name = name[:MAX_NAME - 9] + "_" + hashlib.sha256(mission.encode("utf-8", "surrogatepass")).hexdigest()[:8]
        changed = True
    package = name + SUFFIX
    assert package.isidentifier() and package.isascii() and not keyword.iskeyword(package), package
    return package, changed


def package_name(mission: str) -> str:
    """The import name of a mission's package (`derive_package_name`)."""
    return derive_package_name(mission)[0]


def naming_warnings(mission) -> list[Diagnostic]:
    """W0801 when the package cannot carry the mission's name as it is."""
    package, changed = derive_package_name(mission.name)
    if not changed:
        return []
    stem = package[:-len(SUFFIX)]
    if IDENTIFIER.match(mission.name):
        labels = ()
        why, help = f"is longer than {MAX_NAME} characters", f"shorten the `mission` line, e.g. `mission {stem}`"
    else:
        span = next((r.span for r in mission.robots if r.span is not None), None)
        labels = (Label(span.source.span(0, 0), "expected `mission NAME` before this"),) if span is not None else ()
        why, help = "is not a Python identifier", f"add a line `mission {stem}` to the mission file"
    return [Diagnostic.warning("W0801", f"the package is named `{package}` since the mission's name "
                                        f"`{escaped(mission.name)}` {why}", *labels, help=help)]


def automaton_of(machine, spec: Spec) -> Automaton:
    """The compact form of an explicit strategy over `spec`'s (user-level) variables."""
    variables = tuple(AutomatonVariable(v.name, v.owner, v.domain) for v in spec.variables)
    column = {name: c for c, name in enumerate(machine.variables)}
    arrays = node_arrays(machine)
    bits = arrays.valuations.astype(np.int64)
    values = np.zeros((len(bits), len(variables)), dtype=np.int64)
    for k, v in enumerate(spec.variables):
        # an enumeration's code is the binary number of its bits (encoding.decode), bit 0 first
        for j, name in enumerate(bit_names(v)):
            values[:, k] |= bits[:, column[name]] << j
        if not v.is_bool:
            assert (values[:, k] < len(v.domain)).all(), v.name  # strategies keep every enumeration in its domain
    goal = arrays.ranks[:, 0]
    return Automaton(variables, values, goal, arrays.offsets, arrays.successors, tuple(machine.initial),
                     machine.recovery,
                     goals=max(1, len(spec.sys_liveness)))


def _where(formula: Formula) -> str:
    span = formula.provenance.span
    if span is None:
        return f"({formula.provenance.origin})"
    line, col = span.source.line_col(span.start)
    return f"{Path(span.source.path).name}:{line}:{col}"


def _assumption(formula: Formula) -> dict[str, Any]:
    from ..printers.ltl import format_expr

    text = formula.provenance.note or format_expr(formula.expr)
    return {"formula": expr_to_json(formula.expr), "text": text, "where": _where(formula)}


def _digest(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


# ------------------------------------------------------------------------------ escaping

def _escape(ch: str) -> str:
    """A Python (and TOML) escape sequence for one character."""
    code = ord(ch)
    if code < 0x10000:
        return f"\\u{code:04x}" if code > 0xFF else f"\\x{code:02x}"
    return f"\\U{code:08x}"


def escaped(text: str) -> str:
    """`text` with every character that is not printable (newlines, controls, bidirectional marks,
    undecodable bytes of a file name) written as its escape sequence.

    >>> print(escaped("a\\nb\\u202e"))
    a\\nb\\u202e
    """
    named = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}
    return "".join(ch if ch.isprintable() else named.get(ch) or _escape(ch) for ch in text)


def docstring(text: str) -> str:
    """A triple-quoted Python string literal holding exactly `text`: backslashes and quotes escaped,
    every character that is not printable, except newlines, as its escape sequence.

    >>> print(docstring('say "hi" \\\\ \\x1b')[3:-3])
    say \\"hi\\" \\\\ \\x1b
    """
    body = []
    for ch in text:
        if ch in "\\\"":
            body.append("\\" + ch)
        elif ch == "\n" or ch.isprintable():
            body.append(ch)
        else:
            body.append(_escape(ch))
    return '"""' + "".join(body) + '"""'


def toml_string(text: str) -> str:
    """A TOML basic string holding `text` (quotes, backslashes and non-printable characters escaped;
    a lone surrogate, which TOML cannot hold, becomes U+FFFD).

    >>> print(toml_string('say "hi"\\n'))
    "say \\"hi\\"\\u000A"
    """
    body = []
    for ch in text:
        code = ord(ch)
        if ch in "\\\"":
            body.append("\\" + ch)
        elif 0xD800 <= code <= 0xDFFF:
            body.append("\\uFFFD")
        elif not ch.isprintable():
            body.append(f"\\u{code:04X}" if code < 0x10000 else f"\\U{code:08X}")
        else:
            body.append(ch)
    return '"' + "".join(body) + '"'


def _sensor_variables(spec: Spec) -> list[str]:
    """The env Booleans that are sensors: neither deadlock inputs nor action completions."""
    special = set(spec.motion.deadlock_inputs) | {a.completion for a in spec.motion.actions}
    return [v.name for v in spec.variables if v.owner == ENV and v.is_bool and v.name not in special]


def _robots(mission, spec: Spec) -> list[dict[str, Any]]:
    motion = spec.motion
    robots = []
    sensors_all = _sensor_variables(spec)
    for r in mission.robots:
        m = motion.robot(r.name)
        prefix = r.name + "."
        sensors = [[name[len(prefix):], name] for name in sensors_all if name.startswith(prefix)]
        actions = [[a.activation[len(prefix):], a.activation, a.completion] for a in motion.actions
                   if a.activation.startswith(prefix)]
        robots.append({"name": r.name, "model": asdict(r.model), "start": r.start, "region": m.region,
                       "target": m.target, "blocked": m.blocked, "memory": list(m.memory),
                       "sensors": sensors, "actions": actions})
    return robots


def manifest(mission, spec: Spec, automaton: Automaton, *, options: dict[str, Any],
             revisions: list[str], stats: dict[str, Any]) -> dict[str, Any]:
    robot_names = {r.name for r in mission.robots}
    global_sensors = [[n, n] for n in _sensor_variables(spec) if n.split(".")[0] not in robot_names]
    source = Path(mission.path)
    doc = {
        "format": FORMAT,
        "version": VERSION,
        "rmc_version": __version__,
        "mission": mission.name,
        "package": package_name(mission.name),
        "source": {"file": source.name, "sha256": _digest(source)},
        "map": {"name": mission.workspace.name, "dimension": mission.workspace.dimension,
                "sha256": hashlib.sha256(mission.workspace.dumps().encode()).hexdigest()},
        "passes": list(spec.passes),
        "options": options,
        "robots": _robots(mission, spec),
        "pairs": [[p.first, p.second, p.blocked] for p in spec.motion.pairs],
        "sensors": global_sensors,
        "dynamic_obstacles": mission.dynamic_obstacles,
        "planner": asdict(Settings()),
        "sensing": asdict(SensingSettings()),
        "revisions": revisions,
        "automaton": {"states": len(automaton), "transitions": automaton.edges, "recovery": automaton.recovery,
                      **stats},
    }
    return doc


PYPROJECT = """[build-system]
requires = ["setuptools>=68"]
build-backend = "setuptools.build_meta"

[project]
name = {dist}
version = {version}
description = {description}
requires-python = ">=3.11"
dependencies = [{requirements}]

[tool.setuptools]
packages = [{package}]

[tool.setuptools.package-data]
# the copy of the runtime is installed as files of the package: it is imported only from inside it
{package} = ["data/*.json", "_rmc/*.py", "_rmc/runtime/*.py", "_rmc/runtime/geometry/*.py",
    "_rmc/runtime/simulator/*.py", "_rmc/runtime/data/*.json", "_rmc/stdlib/*.py", "_rmc/stdlib/*.json"]
"""

INIT_DOC = """Controller for the mission `{mission}`, generated by rmc {version} from {source} (sha256 {digest:.12}).

    import {package} as c
    ctl = c.Controller(seed=0)
    commands = ctl.step(observation)     # c.Observation -> Commands

`python -m {package} simulate --help` runs it in the simulator. Importing it checks its data
(`Package.load` of rmc's runtime, which the package carries in `_rmc/`).
"""

INIT = '''{doc}

from pathlib import Path as _Path

from ._rmc.runtime.agents import Agent
from ._rmc.runtime.controller import (Commands, Controller as _Controller, ControllerError, Observation, Obstacle,
                                      Package as _Package, RobotCommand, RobotObservation)
from ._rmc.runtime.models import State
from ._rmc.runtime.tracking import Drive, Tracker

MISSION = {mission}
SOURCE = {source}
DATA = _Path(__file__).resolve().parent / "data"
package = _Package.load(DATA)
manifest = package.manifest

__all__ = ["Agent", "Commands", "Controller", "ControllerError", "DATA", "Drive", "MISSION", "Observation",
           "Obstacle", "RobotCommand", "RobotObservation", "SOURCE", "State", "Tracker", "manifest", "simulate"]


class Controller(_Controller):
    """The executor of this mission: see `rmc.runtime.controller.Controller`."""

    def __init__(self, seed: int = 0, **options):
        super().__init__(package, seed=seed, **options)


def simulate(**options):
    """Run the mission in the simulator (`rmc.runtime.simulator.simulate`); returns the result."""
    from ._rmc.runtime.simulator import simulate as _simulate

    return _simulate(package, **options)
'''

MAIN = '''"""`python -m {package} simulate ...`: the simulator on this package."""

import sys

from ._rmc.runtime.simulator import main

from . import DATA

sys.exit(main(sys.argv[1:], package=DATA, prog={prog}))
'''

RUNTIME_INIT = '''"""The runtime of rmc {version} (`rmc.runtime` and `rmc.stdlib`), copied into this controller package
so that it needs numpy and scipy only. `rmc verify` checks every file against the manifest."""

__version__ = {version!r}
'''

README = """# {package}

Controller for the mission `{mission}` (map `{map}`, {robots}), generated by rmc {version} from
`{source}`. It carries the runtime it needs and depends on numpy and scipy only: `pip install .`,
then:

```python
import {package} as c
ctl = c.Controller(seed=0)
commands = ctl.step(observation)
```

or simulate: `python -m {package} simulate --seed 0 --plot run.png`.

Strategy: {states:,} states, {transitions:,} transitions{recovery}. Passes: {passes}.
"""


def _python(text: str, doc: str | None = None) -> bytes:
    """Generated Python source, checked to parse (and to carry exactly `doc` as its docstring)."""
    tree = ast.parse(text)
    assert doc is None or ast.get_docstring(tree, clean=False) == doc, "a docstring escaped its quotes"
    return text.encode("utf-8")


def package_files(mission, spec: Spec, automaton: Automaton, *, options: dict[str, Any], revisions: list[str],
                  stats: dict[str, Any]) -> dict[str, bytes]:
    """Every file of the project folder, by its path relative to the folder."""
    name = package_name(mission.name)
    data = f"{name}/data/"
    doc = manifest(mission, spec, automaton, options=options, revisions=revisions, stats=stats)
    assumptions = {"initial": [_assumption(f) for f in spec.env_init],
                   "safety": [_assumption(f) for f in spec.env_safety]}
    files = {
        data + "automaton.json": automaton.dumps().encode("utf-8"),
        data + "workspace.json": mission.workspace.dumps().encode("utf-8"),
        data + "assumptions.json": (json.dumps(assumptions, indent=1, sort_keys=True) + "\n").encode("utf-8"),
        data + "models.json": robot_models.package_models(r.model for r in mission.robots).encode("utf-8"),
    }
    source, digest = doc["source"]["file"], doc["source"]["sha256"]
    init_doc = INIT_DOC.format(mission=escaped(mission.name), version=__version__, source=escaped(source),
                               digest=digest, package=name)
    files[f"{name}/__init__.py"] = _python(INIT.format(doc=docstring(init_doc), mission=repr(mission.name),
                                                       source=repr(source)), init_doc)
    files[f"{name}/__main__.py"] = _python(MAIN.format(package=name, prog=repr(f"python -m {name}")))
    files.update({f"{name}/{path}": content for path, content in runtime_files().items()})
    doc["files"] = {path[len(data):]: integrity.digest(content) for path, content in files.items()
                    if path.startswith(data)}
    doc["code"] = {f: integrity.digest(files[f"{name}/{f}"]) for f in integrity.CODE_FILES + integrity.RUNTIME_FILES}
    assert sorted(doc["files"]) == sorted(integrity.DATA_FILES), doc["files"]
    files[data + integrity.MANIFEST] = (json.dumps(doc, indent=1, sort_keys=True) + "\n").encode("utf-8")
    dist = re.sub(r"[-_.]+", "-", name).strip("-")
    files["pyproject.toml"] = PYPROJECT.format(
        dist=toml_string(dist), version=toml_string(__version__),
        description=toml_string(f"Controller for the mission {mission.name}, generated by rmc {__version__}"),
        requirements=", ".join(map(toml_string, RUNTIME_REQUIREMENTS)), package=toml_string(name)).encode("utf-8")
    files["README.md"] = README.format(
        package=name, mission=escaped(mission.name), version=__version__, source=escaped(source),
        map=escaped(mission.workspace.name),
        robots=escaped(", ".join(f"{r.name} ({r.model.name})" for r in mission.robots)),
        states=len(automaton), transitions=automaton.edges, recovery=", with recovery" if automaton.recovery else "",
        passes=escaped(", ".join(spec.passes))).encode("utf-8")
    return files


def runtime_files() -> dict[str, bytes]:
    """The package's copy of the runtime, by its path in the package (`integrity.RUNTIME_FILES`): rmc's
    own files, byte for byte, and an `__init__.py` that holds the version."""
    out = {}
    for path in integrity.RUNTIME_FILES:
        rel = path[len(integrity.RUNTIME) + 1:]
        if rel == "__init__.py":
            out[path] = _python(RUNTIME_INIT.format(version=__version__))
        else:
            out[path] = (ROOT / rel).read_bytes()
    return out


def write_package(out: str | Path, mission, spec: Spec, automaton: Automaton, *, options: dict[str, Any],
                  revisions: list[str], stats: dict[str, Any]) -> Path:
    """Write the package for `mission` (the revised `spec` and its strategy) under `out`; returns the
    project directory. The project is built in a fresh temporary folder inside `out`, then moved
    into place, replacing the package of an earlier compile; a link at the project's path is refused,
    and so is anything else there that is not a package rmc wrote. PackageWriteError, naming the path,
    when it cannot be written."""
    name = package_name(mission.name)
    files = package_files(mission, spec, automaton, options=options, revisions=revisions, stats=stats)
    return _install(Path(out), name, files)


def _install(out: Path, name: str, files: dict[str, bytes]) -> Path:
    target = out / name
    try:
        out.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise PackageWriteError(f"cannot write the package into `{out}`: it exists and is not a folder "
                                "(choose another output folder with -o)") from None
    except OSError as exc:
        raise PackageWriteError(f"cannot create the output folder `{out}`: {exc.strerror} (choose another output "
                                "folder with -o, or fix its permissions)") from None
    _check_target(target)
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{name}.", suffix=".tmp", dir=out))
    except OSError as exc:
        raise PackageWriteError(f"cannot write into the output folder `{out}`: {exc.strerror} (choose another "
                                "output folder with -o, or fix its permissions)") from None
    try:
        fresh = staging / name
        os.mkdir(fresh)                      # with the usual permissions, not mkdtemp's private ones
        for rel, content in sorted(files.items()):
            path = fresh / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            with open(path, "xb") as f:
                f.write(content)
        _check_target(target)
        previous = staging / "previous"
        if os.path.lexists(target):
            os.rename(target, previous)
        try:
            os.rename(fresh, target)
        except OSError:
            if os.path.lexists(previous):
                os.rename(previous, target)
            raise
    except OSError as exc:
        raise PackageWriteError(f"cannot write the package `{target}`: {exc.strerror or exc} (choose another "
                                "output folder with -o, or fix its permissions)") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return target


def _check_target(target: Path) -> None:
    """Refuse a project path that is a link, not a folder, or a folder that is not a package rmc wrote."""
    if target.is_symlink():
        raise PackageWriteError(f"`{target}` is a symbolic link: rmc does not write through links (remove it, "
                                "or choose another output folder with -o)")
    if not os.path.lexists(target):
        return
    if not target.is_dir():
        raise PackageWriteError(f"`{target}` exists and is not a folder (remove it, or choose another output "
                                "folder with -o)")
    if any(target.iterdir()) and not _is_package(target):
        raise PackageWriteError(f"`{target}` exists and is not a controller package rmc wrote; rmc replaces only "
                                "its own packages (remove it, or choose another output folder with -o)")


def _is_package(root: Path) -> bool:
    """Whether a folder holds a project rmc wrote (its pyproject.toml says so; links are not followed)."""
    path = root / "pyproject.toml"
    try:
        info = os.lstat(path)
        if not stat.S_ISREG(info.st_mode) or info.st_size > 65536:
            return False
        return "generated by rmc" in path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return False
