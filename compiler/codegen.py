"""Code generation (DESIGN.md §8): a pip-installable controller package for a compiled mission.

    <out>/<mission>_controller/              the project (pyproject.toml, README.md)
    <out>/<mission>_controller/<mission>_controller/
        __init__.py                          `Controller`, `simulate`, `manifest`
        __main__.py                          `python -m <mission>_controller simulate ...`
        data/manifest.json                   rmc version, source hashes, passes, robots, settings
        data/automaton.json                  the strategy (`rmc.runtime.automaton`, compact)
        data/workspace.json                  the map (`rmc.runtime.workspace`)
        data/assumptions.json                env assumptions for the runtime monitor

The package depends on the runtime only (`rmc.runtime` and numpy/scipy); importing it loads no
compiler module, lark, dd or z3. Every file is a function of the mission, its map and the options:
no timestamps, no absolute paths, sorted keys.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..runtime.automaton import Automaton, Variable as AutomatonVariable
from ..runtime.controller import FORMAT, VERSION
from ..runtime.deadlock import SensingSettings
from ..runtime.planner import Settings
from .encoding import decode_valuation
from .ir import ENV, Formula, Spec
from .printers.json import expr_to_json


def package_name(mission: str) -> str:
    return f"{mission}_controller"


def automaton_of(machine, spec: Spec) -> Automaton:
    """The compact form of an explicit strategy over `spec`'s (user-level) variables."""
    variables = tuple(AutomatonVariable(v.name, v.owner, v.domain) for v in spec.variables)
    names = machine.variables
    values = np.zeros((len(machine.nodes), len(variables)), dtype=np.int64)
    for i, node in enumerate(machine.nodes):
        decoded = decode_valuation(spec, dict(zip(names, node.valuation)))
        for k, v in enumerate(variables):
            value = decoded[v.name]
            assert value is not None, (v.name, i)    # strategies keep every enumeration in its domain
            values[i, k] = v.code(value)
    counts = np.array([len(n.successors) for n in machine.nodes], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    successors = np.array([s for n in machine.nodes for s in n.successors], dtype=np.int64)
    goal = np.array([n.rank[0] for n in machine.nodes], dtype=np.int64)
    return Automaton(variables, values, goal, offsets, successors, tuple(machine.initial), machine.recovery)


def _where(formula: Formula) -> str:
    span = formula.provenance.span
    if span is None:
        return f"({formula.provenance.origin})"
    line, col = span.source.line_col(span.start)
    return f"{Path(span.source.path).name}:{line}:{col}"


def _assumption(formula: Formula) -> dict[str, Any]:
    from .printers.ltl import format_expr

    text = formula.provenance.note or format_expr(formula.expr)
    return {"formula": expr_to_json(formula.expr), "text": text, "where": _where(formula)}


def _digest(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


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


PYPROJECT = '''[build-system]
requires = ["setuptools>=68"]
build-backend = "setuptools.build_meta"

[project]
name = "{dist}"
version = "{version}"
description = "Controller for the mission {mission}, generated by rmc {version}"
requires-python = ">=3.11"
dependencies = ["rmc=={version}"]

[tool.setuptools]
packages = ["{package}"]

[tool.setuptools.package-data]
"{package}" = ["data/*.json"]
'''

INIT = '''"""Controller for the mission `{mission}`, generated by rmc {version} from {source} (sha256 {digest:.12}).

    import {package} as c
    ctl = c.Controller(seed=0)
    commands = ctl.step(observation)     # rmc.runtime.controller.Observation -> Commands

`python -m {package} simulate --help` runs it in the simulator.
"""

from pathlib import Path as _Path

from rmc.runtime.controller import (Controller as _Controller, Observation, Package as _Package,
                                    RobotObservation)

DATA = _Path(__file__).resolve().parent / "data"
package = _Package.load(DATA)
manifest = package.manifest

__all__ = ["Controller", "Observation", "RobotObservation", "simulate", "manifest", "DATA"]


class Controller(_Controller):
    """The executor of `{mission}`: see `rmc.runtime.controller.Controller`."""

    def __init__(self, seed: int = 0, **options):
        super().__init__(package, seed=seed, **options)


def simulate(**options):
    """Run the mission in the simulator (`rmc.runtime.simulator.simulate`); returns the result."""
    from rmc.runtime.simulator import simulate as _simulate

    return _simulate(package, **options)
'''

MAIN = '''"""`python -m {package} simulate ...`: the simulator on this package."""

import sys

from rmc.runtime.simulator import main

from . import DATA

sys.exit(main(sys.argv[1:], package=DATA, prog="python -m {package}"))
'''

README = '''# {package}

Controller for the mission `{mission}` (map `{map}`, {robots}), generated by rmc {version} from
`{source}`. Install beside rmc with `pip install .`, then:

```python
import {package} as c
ctl = c.Controller(seed=0)
commands = ctl.step(observation)
```

or simulate: `python -m {package} simulate --seed 0 --plot run.png`.

Strategy: {states:,} states, {transitions:,} transitions{recovery}. Passes: {passes}.
'''


def write_package(out: str | Path, mission, spec: Spec, automaton: Automaton, *, options: dict[str, Any],
                  revisions: list[str], stats: dict[str, Any]) -> Path:
    """Write the package for `mission` (the revised `spec` and its strategy) under `out`; returns the
    project directory."""
    name = package_name(mission.name)
    root = Path(out) / name
    data = root / name / "data"
    data.mkdir(parents=True, exist_ok=True)
    doc = manifest(mission, spec, automaton, options=options, revisions=revisions, stats=stats)
    assumptions = {"initial": [_assumption(f) for f in spec.env_init],
                   "safety": [_assumption(f) for f in spec.env_safety]}
    files = {
        data / "manifest.json": json.dumps(doc, indent=1, sort_keys=True) + "\n",
        data / "automaton.json": automaton.dumps(),
        data / "workspace.json": mission.workspace.dumps(),
        data / "assumptions.json": json.dumps(assumptions, indent=1, sort_keys=True) + "\n",
    }
    fields = {"package": name, "dist": name.replace("_", "-"), "mission": mission.name, "version": __version__,
              "source": doc["source"]["file"], "digest": doc["source"]["sha256"], "map": mission.workspace.name,
              "robots": ", ".join(f"{r.name} ({r.model.name})" for r in mission.robots),
              "states": len(automaton), "transitions": automaton.edges,
              "recovery": ", with recovery" if automaton.recovery else "", "passes": ", ".join(spec.passes)}
    files[root / "pyproject.toml"] = PYPROJECT.format(**fields)
    files[root / "README.md"] = README.format(**fields)
    files[root / name / "__init__.py"] = INIT.format(**fields)
    files[root / name / "__main__.py"] = MAIN.format(**fields)
    for path, text in sorted(files.items()):
        path.write_text(text, encoding="utf-8")
    return root
