"""JSON form of a Spec (`print_json`) and its reader (`read_json`); schema `rmc-spec`, version 1.

    {"format": "rmc-spec", "version": 1, "name": str, "passes": [str],
     "variables": [{"name": str, "owner": "env" | "sys", "domain": null | [str]}],
     "env_init" | "env_safety" | "env_liveness" | "sys_init" | "sys_safety" | "sys_liveness":
         [{"formula": F, "provenance": P}],
     "motion": {"robots": [{"name", "region", "target", "blocked": str | null, "memory": [str]}],
                "actions": [{"name", "activation", "completion"}], "pairs": [{"first", "second", "blocked"}],
                "regions": [str], "adjacency": [[region, [region]]]}}
    (`blocked`, `memory` and `pairs` are optional when reading: null, [] and [] by default)

    F = true | false | ["var", name] | ["eq", name, value] | ["not", F] | ["next", F]
      | ["and", F...] | ["or", F...] | ["implies", F, F] | ["iff", F, F]
    P = {"origin": str, "note": str}, plus, when the formula has a source span,
        "file": str and "line", "column", "end_line", "end_column": int   (1-based; end exclusive)

All six sections are always present; keys are sorted; top-level lists have one element per line.
`read_json(print_json(s), check=False) == s` for every Spec the dataclasses allow (And/Or of any
arity, nested `next`, undeclared names). By default (`check=True`, what the command line reads)
the formulas must be well-formed for their sections (`ir.section_problems`: declared variables and
values, `next` where slugs allows it), and `["and"]` / `["or"]` are read as `true` / `false`.
Provenance comes back with its origin and note; its span is restored only when the caller passes
the source text of its file (`sources={path: Source}`), otherwise it is None (the location is
dropped, not moved into the note). Formulas are trees: a DAG read from slugsin memory is written
expanded. Printing never recurses; reading relies on Python's `json`, which rejects nesting deeper
than about `MAX_NESTING` levels. Errors: E0731, located when the problem has a place in the text (a
syntax error, nesting too deep, an integer too long to read, an escape of half a surrogate pair),
otherwise named by its path in the document (`sys_safety[0].formula`).

>>> from rmc.compiler.ir import Spec, Variable, Formula, Var, ENV
>>> s = Spec("s", (Variable("a", ENV),), env_init=(Formula(Var("a")),))
>>> read_json(print_json(s)) == s
True
"""

from __future__ import annotations

import json
import re
from typing import Mapping

from ..diagnostics import Diagnostic, DiagnosticError, Label, Source, Span
from ..ir import (ENV, SECTIONS, SYS, ActionPair, And, Const, Eq, Expr, Formula, Iff, Implies,
                  Motion, Next, Not, Or, PairDeadlock, Provenance, RobotMotion, Spec, Var, Variable,
                  section_problems)

FORMAT = "rmc-spec"
VERSION = 1

_UNARY = {Not: "not", Next: "next"}
_BINARY = {Implies: "implies", Iff: "iff"}
_NARY = {And: "and", Or: "or"}
_OPS = {v: k for d in (_UNARY, _BINARY, _NARY) for k, v in d.items()}


def expr_to_json(expr: Expr):
    """The JSON tree of an expression (iterative; shared sub-expressions are written out)."""
    done: dict[int, object] = {}
    stack: list[tuple[Expr, bool]] = [(expr, False)]
    while stack:
        e, ready = stack.pop()
        if id(e) in done:
            continue
        kids = e.children()
        if kids and not ready:
            stack.append((e, True))
            stack.extend((c, False) for c in kids)
            continue
        if isinstance(e, Const):
            out: object = e.value
        elif isinstance(e, Var):
            out = ["var", e.name]
        elif isinstance(e, Eq):
            out = ["eq", e.name, e.value]
        else:
            op = _UNARY.get(type(e)) or _BINARY.get(type(e)) or _NARY.get(type(e))
            assert op is not None, e
            out = [op] + [done[id(c)] for c in kids]
        done[id(e)] = out
    return done[id(expr)]


def _provenance_to_json(p: Provenance) -> dict:
    out: dict[str, object] = {"origin": p.origin, "note": p.note}
    if p.span is not None:
        line, col = p.span.source.line_col(p.span.start)
        end_line, end_col = p.span.source.line_col(p.span.end)
        out.update(file=p.span.path, line=line, column=col, end_line=end_line, end_column=end_col)
    return out


def spec_to_json(spec: Spec) -> dict:
    """The schema-1 document of a spec, as plain Python data."""
    m = spec.motion
    doc: dict[str, object] = {
        "format": FORMAT,
        "version": VERSION,
        "name": spec.name,
        "passes": list(spec.passes),
        "variables": [{"name": v.name, "owner": v.owner, "domain": None if v.domain is None else list(v.domain)}
                      for v in spec.variables],
        "motion": {
            "robots": [{"name": r.name, "region": r.region, "target": r.target, "blocked": r.blocked,
                        "memory": list(r.memory)} for r in m.robots],
            "actions": [{"name": a.name, "activation": a.activation, "completion": a.completion}
                        for a in m.actions],
            "pairs": [{"first": p.first, "second": p.second, "blocked": p.blocked} for p in m.pairs],
            "regions": list(m.regions),
            "adjacency": [[region, list(ns)] for region, ns in m.adjacency],
        },
    }
    for section, formulas in spec.sections():
        doc[section] = [{"formula": expr_to_json(f.expr), "provenance": _provenance_to_json(f.provenance)}
                        for f in formulas]
    return doc


def _compact(value) -> str:
    """One-line JSON with sorted keys, written without recursion (formula trees can be deep)."""
    out: list[str] = []
    stack: list = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, _Raw):
            out.append(v.text)
        elif isinstance(v, list):
            items: list = [_Raw("[")]
            for i, x in enumerate(v):
                items += [_Raw(", ")] if i else []
                items.append(x)
            stack += reversed(items + [_Raw("]")])
        elif isinstance(v, dict):
            items = [_Raw("{")]
            for i, k in enumerate(sorted(v)):
                items += [_Raw((", " if i else "") + json.dumps(k, ensure_ascii=False) + ": "), v[k]]
            stack += reversed(items + [_Raw("}")])
        else:
            out.append(json.dumps(v, ensure_ascii=False))
    return "".join(out)


class _Raw:
    __slots__ = ("text",)

    def __init__(self, text: str):
        self.text = text


def _dump(value, depth: int) -> str:
    """Containers at depth 0 and 1 one entry per line, deeper ones on a single line."""
    if depth >= 2 or not isinstance(value, (dict, list)) or not value:
        return _compact(value)
    pad = "  " * (depth + 1)
    if isinstance(value, dict):
        items = [f"{pad}{json.dumps(k, ensure_ascii=False)}: {_dump(value[k], depth + 1)}" for k in sorted(value)]
        return "{\n" + ",\n".join(items) + "\n" + "  " * depth + "}"
    return "[\n" + ",\n".join(pad + _dump(v, depth + 1) for v in value) + "\n" + "  " * depth + "]"


def print_json(spec: Spec) -> str:
    """The spec as deterministic JSON text (schema `rmc-spec` version 1)."""
    return _dump(spec_to_json(spec), 0) + "\n"


# ----------------------------------------------------------------------------------------- reading

class _SchemaError(Exception):
    pass


def _expect(cond: bool, where: str, what: str) -> None:
    if not cond:
        raise _SchemaError(f"{where}: expected {what}")


def _str(value, where: str) -> str:
    _expect(isinstance(value, str), where, "a string")
    return value


def _strs(value, where: str) -> tuple[str, ...]:
    _expect(isinstance(value, list), where, "a list of strings")
    return tuple(_str(v, f"{where}[{i}]") for i, v in enumerate(value))


def _obj(value, where: str, keys: tuple[str, ...]) -> dict:
    _expect(isinstance(value, dict), where, "an object")
    missing = [k for k in keys if k not in value]
    _expect(not missing, where, "key(s) " + ", ".join(f"`{k}`" for k in missing))
    return value


def json_to_expr(tree, where: str = "formula", *, empty_as_constant: bool = False) -> Expr:
    """An expression from its JSON tree (iterative); with `empty_as_constant`, an `and` or `or` of no
    arguments is read as the constant it means."""
    done: dict[int, Expr] = {}
    stack: list[tuple[object, str, bool]] = [(tree, where, False)]
    while stack:
        node, at, ready = stack.pop()
        if isinstance(node, bool):
            done[id(node)] = Const(node)
            continue
        _expect(isinstance(node, list) and node and isinstance(node[0], str), at,
                "true, false or a list starting with an operator name")
        op = node[0]
        if op in ("var", "eq"):
            _expect(len(node) == (2 if op == "var" else 3), at, f"[\"{op}\", name{', value' if op == 'eq' else ''}]")
            names = [_str(x, f"{at}[{i + 1}]") for i, x in enumerate(node[1:])]
            done[id(node)] = Var(names[0]) if op == "var" else Eq(names[0], names[1])
            continue
        _expect(op in _OPS, at, "one of " + ", ".join(sorted({"var", "eq", *_OPS})))
        kind = _OPS[op]
        args = node[1:]
        if kind in _UNARY:
            _expect(len(args) == 1, at, f"one argument of `{op}`")
        elif kind in _BINARY:
            _expect(len(args) == 2, at, f"two arguments of `{op}`")
        if not ready:
            stack.append((node, at, True))
            stack.extend((a, f"{at}[{i + 1}]", False) for i, a in enumerate(args))
            continue
        kids = [done[id(a)] for a in args]
        if kind in _NARY:
            done[id(node)] = Const(kind is And) if empty_as_constant and not kids else kind(tuple(kids))
        else:
            done[id(node)] = kind(*kids)
    return done[id(tree)]


def _provenance(value, where: str, sources: Mapping[str, Source]) -> Provenance:
    p = _obj(value, where, ("origin", "note"))
    origin, note = _str(p["origin"], f"{where}.origin"), _str(p["note"], f"{where}.note")
    span: Span | None = None
    src = sources.get(p.get("file")) if isinstance(p.get("file"), str) else None
    if src is not None:
        keys = ("line", "column", "end_line", "end_column")
        _expect(all(isinstance(p.get(k), int) and p[k] >= 1 for k in keys), where, "1-based line and column numbers")
        start, end = (_offset(src, p["line"], p["column"]), _offset(src, p["end_line"], p["end_column"]))
        if start is not None and end is not None and start <= end:
            span = src.span(start, end)
    return Provenance(span, origin, note)


def _offset(src: Source, line: int, column: int) -> int | None:
    """The character offset of a 1-based line and column (None when outside the text)."""
    start = 0
    for _ in range(line - 1):
        start = src.text.find("\n", start) + 1
        if start == 0:
            return None
    offset = start + column - 1
    return offset if offset <= len(src.text) and src.line_col(offset) == (line, column) else None


_LONG_INTEGER = re.compile(r"-?[0-9]{1000,}")
_BRACKETS = re.compile(r'"(?:[^"\\]|\\.)*"?|[\[\]{}]')
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')
MAX_NESTING = 900           # brackets open at once that `json` reads (it recurses per level)


def _located(source: Source, start: int, end: int, message: str, label: str,
             help: str) -> DiagnosticError:
    return DiagnosticError(Diagnostic.error("E0731", message, Label(source.span(start, end), label),
                                            help=help))


def _too_deep(source: Source) -> DiagnosticError:
    """E0731 at the first bracket nested deeper than `MAX_NESTING`, outside strings."""
    depth = 0
    for m in _BRACKETS.finditer(source.text):
        ch = m.group()
        if ch in "[{":
            depth += 1
            if depth > MAX_NESTING:
                return _located(source, m.start(), m.start() + 1,
                                f"`{source.path}` nests too deeply to be read",
                                f"more than {MAX_NESTING} brackets open here",
                                help="formulas this deep do not fit the JSON form; use the `.ltl` form")
        elif ch in "]}":
            depth -= 1
    return _located(source, 0, 0, f"`{source.path}` nests too deeply to be read", "in this file",
                    help="formulas this deep do not fit the JSON form; use the `.ltl` form")


def _lone_surrogate(source: Source, doc) -> DiagnosticError | None:
    """E0731 when a string of the document holds half a surrogate pair (only an escape such as
    `\\udc80` can put it there), located at the first such string."""
    stack, found = [doc], False
    while stack and not found:
        v = stack.pop()
        if isinstance(v, str):
            found = _has_surrogate(v)
        elif isinstance(v, dict):
            stack.extend(v.keys())
            stack.extend(v.values())
        elif isinstance(v, list):
            stack.extend(v)
    if not found:
        return None
    start = end = 0
    for m in _STRING.finditer(source.text):
        if "\\" in m.group() and _has_surrogate(json.loads(m.group())):
            start, end = m.start(), m.end()
            break
    return _located(source, start, end, "a string holds half a surrogate pair, which is not a character",
                    "not valid text", help="write the character itself, or both halves of its pair")


def _has_surrogate(text: str) -> bool:
    return any(0xD800 <= ord(ch) <= 0xDFFF for ch in text)


def read_json(source: Source | str, path: str = "<json>", *,
              sources: Mapping[str, Source] | None = None, check: bool = True) -> Spec:
    """A Spec from schema-1 JSON text (a `Source`, or a string named `path`); `check=False` reads
    any IR the dataclasses allow (see the module docstring)."""
    if isinstance(source, str):
        source = Source(path, source)
    try:
        doc = json.loads(source.text)
    except json.JSONDecodeError as e:
        raise DiagnosticError(Diagnostic.error(
            "E0731", f"not valid JSON: {e.msg}", Label(source.span(e.pos, e.pos + 1), "here"))) from None
    except RecursionError:
        raise _too_deep(source) from None
    except ValueError:     # an integer with more digits than Python converts
        m = _LONG_INTEGER.search(source.text)
        start, end = (m.start(), m.end()) if m else (0, 0)
        raise _located(source, start, end, "a number too long to read", "too many digits",
                       help="numbers in an rmc spec are small integers (version, line and column)") from None
    surrogate = _lone_surrogate(source, doc)
    if surrogate is not None:
        raise surrogate
    try:
        return _spec(doc, sources or {}, check)
    except _SchemaError as e:
        raise DiagnosticError(Diagnostic.error(
            "E0731", f"`{source.path}` is not an rmc spec: {e}",
            help=f"the format is described in rmc.compiler.printers.json (`{FORMAT}` version {VERSION})")) from None


def _spec(doc, sources: Mapping[str, Source], check: bool) -> Spec:
    _obj(doc, "document", ("format", "version"))
    _expect(doc["format"] == FORMAT, "format", f"\"{FORMAT}\"")
    _expect(doc["version"] == VERSION, "version", f"{VERSION} (this rmc reads version {VERSION} only)")
    _obj(doc, "document", ("name", "variables", "passes", "motion") + SECTIONS)
    variables = []
    _expect(isinstance(doc["variables"], list), "variables", "a list")
    seen = set()
    for i, v in enumerate(doc["variables"]):
        at = f"variables[{i}]"
        _obj(v, at, ("name", "owner", "domain"))
        name = _str(v["name"], f"{at}.name")
        _expect(v["owner"] in (ENV, SYS), f"{at}.owner", "\"env\" or \"sys\"")
        domain = None if v["domain"] is None else _strs(v["domain"], f"{at}.domain")
        _expect(domain is None or (domain and len(set(domain)) == len(domain)), f"{at}.domain",
                "null or a non-empty list of distinct values")
        _expect(name not in seen, f"{at}.name", "a name not declared before")
        seen.add(name)
        variables.append(Variable(name, v["owner"], domain))
    m = _obj(doc["motion"], "motion", ("robots", "actions", "regions", "adjacency"))
    _expect(isinstance(m["robots"], list) and isinstance(m["actions"], list) and isinstance(m["adjacency"], list),
            "motion", "lists of robots, actions and adjacency")
    robots = []
    for i, r in enumerate(m["robots"]):
        at = f"motion.robots[{i}]"
        names = [_str(_obj(r, at, ("name", "region", "target"))[k], f"{at}.{k}") for k in ("name", "region", "target")]
        blocked = r.get("blocked")
        robots.append(RobotMotion(*names, None if blocked is None else _str(blocked, f"{at}.blocked"),
                                  _strs(r.get("memory", []), f"{at}.memory")))
    pairs = []
    _expect(isinstance(m.get("pairs", []), list), "motion.pairs", "a list")
    for i, p in enumerate(m.get("pairs", [])):
        at = f"motion.pairs[{i}]"
        keys = ("first", "second", "blocked")
        pairs.append(PairDeadlock(*(_str(_obj(p, at, keys)[k], f"{at}.{k}") for k in keys)))
    actions = tuple(ActionPair(*(_str(_obj(a, f"motion.actions[{i}]", ("name", "activation", "completion"))[k],
                                      f"motion.actions[{i}].{k}") for k in ("name", "activation", "completion")))
                    for i, a in enumerate(m["actions"]))
    adjacency = []
    for i, entry in enumerate(m["adjacency"]):
        _expect(isinstance(entry, list) and len(entry) == 2, f"motion.adjacency[{i}]", "[region, [regions]]")
        adjacency.append((_str(entry[0], f"motion.adjacency[{i}][0]"), _strs(entry[1], f"motion.adjacency[{i}][1]")))
    motion = Motion(tuple(robots), actions, _strs(m["regions"], "motion.regions"), tuple(adjacency), tuple(pairs))
    sections = {}
    table = {v.name: v for v in variables}
    for section in SECTIONS:
        _expect(isinstance(doc[section], list), section, "a list")
        formulas = []
        for i, entry in enumerate(doc[section]):
            at = f"{section}[{i}]"
            _obj(entry, at, ("formula", "provenance"))
            expr = json_to_expr(entry["formula"], f"{at}.formula", empty_as_constant=check)
            problems = section_problems(table, section, expr) if check else []
            _expect(not problems, f"{at}.formula", "a formula allowed in this section: "
                                                   + "; ".join(problems[:3]))
            formulas.append(Formula(expr, _provenance(entry["provenance"], f"{at}.provenance", sources)))
        sections[section] = tuple(formulas)
    return Spec(_str(doc["name"], "name"), tuple(variables), motion=motion,
                passes=_strs(doc["passes"], "passes"), **sections)
