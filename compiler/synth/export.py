"""Strategy and counterstrategy export: JSON (schema `rmc-strategy` v1), DOT, and slugs's explicit text.

JSON schema (keys sorted, deterministic)::

    {"format": "rmc-strategy", "version": 1,
     "kind": "strategy" | "counterstrategy",
     "spec": NAME, "inputs": [BIT, ...], "outputs": [BIT, ...],
     "robotics_init": BOOL, "initial": [NODE, ...], "initial_input": null | [0|1, ...],
     "nodes": [{"rank": [INT, ...], "state": [0|1, ...], "successors": [NODE, ...],
                "env_move": null | [0|1, ...]}, ...],
     "recovery": true}      (only for strategies with recovery; absent means false)

`state` lists the values of `inputs + outputs` in order; node i is the i-th entry of `nodes`. The meaning
of `rank`, `env_move` and `initial_input` is that of `rmc.compiler.synth.machine`.

The explicit text is the format of slugs's `--explicitStrategy` / `--counterStrategy` output
(`State N with rank R -> <bit:0, ...>` then a tab and `With successors : a, b`), so the two tools' answers
can be diffed; a node without successors reads `With no successors.`, and counterstrategy ranks are
printed `(j,i)` as slugs prints them.
"""

from __future__ import annotations

import json

from ..diagnostics import Diagnostic, DiagnosticError
from ..encoding import decode_valuation
from ..ir import Spec
from .machine import COUNTERSTRATEGY, Machine, Node

FORMAT = "rmc-strategy"
VERSION = 1
DOT_LIMIT = 2000


def _bits(values) -> list[int]:
    return [int(v) for v in values]


def to_json(machine: Machine) -> str:
    doc = {
        "format": FORMAT,
        "version": VERSION,
        "kind": machine.kind,
        "spec": machine.spec.name,
        "inputs": list(machine.inputs),
        "outputs": list(machine.outputs),
        "robotics_init": machine.robotics_init,
        "initial": list(machine.initial),
        "initial_input": None if machine.initial_input is None else _bits(machine.initial_input),
        "nodes": [{"rank": list(n.rank), "state": _bits(n.valuation), "successors": list(n.successors),
                   "env_move": None if n.env_move is None else _bits(n.env_move)} for n in machine.nodes],
    }
    if machine.recovery:
        doc["recovery"] = True
    return json.dumps(doc, sort_keys=True, separators=(",", ":")) + "\n"


def from_json(text: str, spec: Spec) -> Machine:
    """Read a machine written by `to_json`; `spec` is the Boolean spec it is over."""
    try:
        doc = json.loads(text)
        if doc.get("format") != FORMAT or doc.get("version") != VERSION:
            raise ValueError(f"not an {FORMAT} v{VERSION} document")
        nodes = tuple(Node(tuple(bool(b) for b in n["state"]), tuple(n["rank"]), tuple(n["successors"]),
                           None if n["env_move"] is None else tuple(bool(b) for b in n["env_move"]))
                      for n in doc["nodes"])
        return Machine(doc["kind"], spec, tuple(doc["inputs"]), tuple(doc["outputs"]), nodes,
                       tuple(doc["initial"]), doc["robotics_init"],
                       None if doc["initial_input"] is None else tuple(bool(b) for b in doc["initial_input"]),
                       bool(doc.get("recovery", False)))
    except (ValueError, KeyError, TypeError, AssertionError) as exc:
        raise DiagnosticError(Diagnostic.error(
            "E0801", f"not a valid strategy file: {exc}",
            help=f"strategy files are written by `rmc synth --strategy OUT.json` ({FORMAT} v{VERSION})"))


def _rank_text(machine: Machine, node: Node) -> str:
    if machine.kind == COUNTERSTRATEGY:
        return f"({node.rank[0]},{node.rank[1]})"
    return str(node.rank[0])


def to_slugs_text(machine: Machine) -> str:
    """The explicit machine in slugs's text format (states numbered by their index)."""
    names = machine.variables
    out = []
    for i, n in enumerate(machine.nodes):
        values = ", ".join(f"{name}:{int(v)}" for name, v in zip(names, n.valuation))
        out.append(f"State {i} with rank {_rank_text(machine, n)} -> <{values}>")
        out.append("\tWith successors : " + ", ".join(map(str, n.successors)) if n.successors
                   else "\tWith no successors.")
    return "\n".join(out) + "\n"


def to_dot(machine: Machine, original: Spec | None = None, *, limit: int = DOT_LIMIT) -> str:
    """Graphviz DOT of a small machine; node labels in the user's names when `original` is given."""
    if len(machine) > limit:
        raise DiagnosticError(Diagnostic.error(
            "E0802", f"the {machine.kind} has {len(machine)} states, too many to draw (limit {limit})",
            help="export JSON or slugs text instead, or simplify the specification"))
    lines = [f"digraph {json.dumps(machine.spec.name)} {{", "  node [shape=box, fontname=monospace];"]
    initial = set(machine.initial)
    for i, n in enumerate(machine.nodes):
        bits = dict(zip(machine.variables, n.valuation))
        values = decode_valuation(original, bits) if original is not None else bits
        label = "\n".join([f"{i} (rank {_rank_text(machine, n)})"]
                           + [f"{k} = {_value(v)}" for k, v in values.items()])
        style = ", penwidth=2" if i in initial else ""
        lines.append(f"  n{i} [label={json.dumps(label)}{style}];")  # JSON escapes are DOT escapes
    for i, n in enumerate(machine.nodes):
        for s in n.successors:
            lines.append(f"  n{i} -> n{s};")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _value(v) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    return "?" if v is None else str(v)
