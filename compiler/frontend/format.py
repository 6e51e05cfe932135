"""Canonical printing of RML syntax trees (`rmc fmt`).

One statement per line, single spaces, lists as `A, B and C`, numbers in their shortest round-trip
form, conditions and formulas with the parentheses the user wrote (`Paren`, `LParen`) plus those the
tree needs to read back the same. Comments stay where they were: standalone comments on their own line
before the statement that follows them, a trailing comment after its statement (two spaces before `#`);
comments written inside a statement that spans several lines move before it, except the last, which
trails it. Runs of blank lines become one.

For every tree `t` the parser produces, `parse(format(t)) == t`, and formatting is idempotent.

>>> from rmc.compiler.diagnostics import Source
>>> from rmc.compiler.frontend.parser import parse_mission
>>> print(format_mission(parse_mission(Source("m.rml", "nao1  patrols a,b and c.   # loop\\n\\n\\nalways x"))), end="")
nao1 patrols a, b and c  # loop
<BLANKLINE>
always x
"""

from __future__ import annotations

from typing import Callable, Sequence

from . import ast

__all__ = ["format_mission", "format_map", "format_cond", "format_ltl", "format_number"]


def format_mission(tree: ast.MissionFile) -> str:
    """The canonical text of a mission file."""
    return _layout(tree.items, tree.comments, _mission_item)


def format_map(tree: ast.MapFile) -> str:
    """The canonical text of a map file."""
    return _layout(tree.items, tree.comments, _map_item)


def format_number(value: float) -> str:
    """Shortest text that reads back as `value`: `2`, `0.25`, `-1.5`, `1e-07`."""
    text = repr(float(value)) if value != 0 else "0"   # also -0.0
    return text[:-2] if text.endswith(".0") else text


# ------------------------------------------------------------------------------------ layout

def _lines_of(item) -> tuple[int, int] | None:
    span = getattr(item, "span", None)
    if span is None:
        return None
    return span.line, span.source.line_col(max(span.start, span.end - 1))[0]


def _layout(items: Sequence, comments: Sequence[ast.Comment], render: Callable) -> str:
    out: list[str] = []
    pending = sorted(comments, key=lambda c: c.line)
    k = 0
    last_line: int | None = None

    def emit(text: str, first: int | None, last: int | None) -> None:
        nonlocal last_line
        if first is not None and last_line is not None and first > last_line + 1 and out:
            out.append("")
        out.append(text)
        if last is not None:
            last_line = last

    for item in items:
        lines = _lines_of(item)
        if lines is None:
            emit(render(item), None, None)
            continue
        first, last = lines
        while k < len(pending) and pending[k].line < first:
            emit(pending[k].text, pending[k].line, pending[k].line)
            k += 1
        inside = []
        while k < len(pending) and pending[k].line <= last:
            inside.append(pending[k])
            k += 1
        trailing = inside.pop() if inside and inside[-1].trailing else None
        for c in inside:
            emit(c.text, first, first)
        text = render(item)
        emit(text + (f"  {trailing.text}" if trailing else ""), first, last)
    for c in pending[k:]:
        emit(c.text, c.line, c.line)
    return "\n".join(out) + "\n" if out else ""


def _list(names: Sequence[ast.Name]) -> str:
    texts = [n.text for n in names]
    if len(texts) <= 1:
        return "".join(texts)
    return ", ".join(texts[:-1]) + " and " + texts[-1]


# ------------------------------------------------------------------------------------- maps

def _point(p: ast.Point) -> str:
    return "(" + ", ".join(format_number(x) for x in p.coords) + ")"


def _shape(s: ast.Shape) -> str:
    if isinstance(s, ast.BoxShape):
        return f"box {_point(s.lo)} {_point(s.hi)}"
    if isinstance(s, ast.PolygonShape):
        return "polygon " + " ".join(_point(p) for p in s.points)
    if isinstance(s, ast.PolyhedronShape):
        return "polyhedron " + " ".join(_point(p) for p in s.points)
    if isinstance(s, ast.MeshShape):
        return f'mesh "{s.path}"'
    raise TypeError(f"not a shape: {s!r}")


def _map_item(item: ast.MapItem) -> str:
    if isinstance(item, ast.MapHeader):
        return f"map {item.name.text}"
    if isinstance(item, ast.DimensionDecl):
        return f"dimension {item.value}"
    if isinstance(item, ast.BoundaryDecl):
        return f"boundary {_shape(item.shape)}"
    if isinstance(item, ast.RegionDecl):
        return f"region {item.name.text} {_shape(item.shape)}"
    if isinstance(item, ast.ObstacleDecl):
        return f"obstacle {item.name.text} {_shape(item.shape)}"
    if isinstance(item, ast.LinkDecl):
        return f"{'connect' if item.connect else 'disconnect'} {item.a.text} {item.b.text}"
    raise TypeError(f"not a map statement: {item!r}")


# ---------------------------------------------------------------------------------- missions

def _subject(s: ast.Subject) -> str:
    return "each robot" if s.name is None else s.name.text


def _target(t: ast.NameOrGroup) -> str:
    return t.text if isinstance(t, ast.Name) else f"{t.quant} {t.group.text}"


def _consequence(c: ast.Consequence) -> str:
    if isinstance(c, ast.DoesAction):
        return f"{_subject(c.subject)} does {'not ' if c.negated else ''}{c.action.text}"
    if isinstance(c, ast.GoesTo):
        return f"{_subject(c.subject)} goes to {c.region.text}"
    if isinstance(c, ast.StaysThere):
        return f"{_subject(c.subject)} stays there"
    raise TypeError(f"not a consequence: {c!r}")


def _mission_item(item: ast.MissionItem) -> str:
    if isinstance(item, ast.MissionHeader):
        return f"mission {item.name.text}"
    if isinstance(item, ast.UseMap):
        return f'use map "{item.path}"'
    if isinstance(item, ast.RobotDecl):
        if item.plural or len(item.names) != 1:
            return f"robots {_list(item.names)} are {item.model.text}"
        start = f" starting in {item.start.text}" if item.start is not None else ""
        return f"robot {item.names[0].text} is {item.article} {item.model.text}{start}"
    if isinstance(item, ast.StartDecl):
        return f"{item.robot.text} starts in {item.region.text}"
    if isinstance(item, ast.ModelDecl):
        params = ", ".join(f"{p.key.text} {format_number(p.value)}" for p in item.params)
        return f"model {item.name.text} is {item.article} {item.base.text}" + (f" with {params}" if params else "")
    if isinstance(item, (ast.SensorDecl, ast.ActionDecl)):
        word = "sensor" if isinstance(item, ast.SensorDecl) else "action"
        return f"{word} {item.name.text}" + (f" for {_list(item.robots)}" if item.robots else "")
    if isinstance(item, ast.DynamicObstacles):
        return "dynamic obstacles"
    if isinstance(item, ast.GroupDecl):
        return f"group {item.name.text} is {_list(item.members)}"
    if isinstance(item, ast.Patrols):
        return f"{_subject(item.subject)} patrols {_list(item.regions)}"
    if isinstance(item, ast.Visits):
        what = _target(item.group) if item.group is not None else _list(item.regions)
        return f"{_subject(item.subject)} visits {what} infinitely often"
    if isinstance(item, ast.EventuallyVisits):
        return f"{_subject(item.subject)} eventually visits {item.region.text}"
    if isinstance(item, ast.GoesAndStays):
        return f"{_subject(item.subject)} goes to {item.region.text} and stays there"
    if isinstance(item, ast.Avoids):
        return f"{_subject(item.subject)} avoids {_list(item.regions)}"
    if isinstance(item, ast.IfThen):
        return f"if {format_cond(item.cond)} then {_consequence(item.then)}"
    if isinstance(item, ast.DoesIff):
        return f"{_subject(item.subject)} does {item.action.text} if and only if {format_cond(item.cond)}"
    if isinstance(item, ast.DoesNotUnless):
        return f"{_subject(item.subject)} does not {item.action.text} unless {format_cond(item.cond)}"
    if isinstance(item, ast.Always):
        if item.assumed and item.negated:   # no `assume never`: the same meaning, spelt out
            return f"assume always not {_cond(item.cond, _UNARY)}"
        word = "never" if item.negated else "always"
        return f"{'assume ' if item.assumed else ''}{word} {format_cond(item.cond)}"
    if isinstance(item, ast.InfinitelyOften):
        return f"{'assume ' if item.assumed else ''}infinitely often {format_cond(item.cond)}"
    if isinstance(item, ast.AssumeStarts):
        return f"assume {_lname(item.sensor)} starts {'true' if item.value else 'false'}"
    if isinstance(item, ast.RawLtl):
        return f"ltl {item.section}: {format_ltl(item.formula)}"
    raise TypeError(f"not a mission statement: {item!r}")


# -------------------------------------------------------------------------------- conditions

_OR, _AND, _UNARY, _ATOM = 1, 2, 3, 4

_VERB = {
    (ast.InRegion, "present"): "is in", (ast.InRegion, "past"): "was in",
    (ast.MovingTo, "present"): "is moving to", (ast.MovingTo, "past"): "was moving to",
    (ast.Senses, "present"): "senses", (ast.Senses, "past"): "sensed",
    (ast.Doing, "present"): "is doing", (ast.Doing, "past"): "was doing",
    (ast.HasDone, "present"): "has done", (ast.HasDone, "past"): "had done",
}


def format_cond(c: ast.Cond) -> str:
    """A condition as written in RML."""
    return _cond(c, _OR)


def _is_pair(c: ast.Cond) -> bool:
    return isinstance(c, ast.Blocked) and len(c.subjects) > 1


def _level(c: ast.Cond) -> int:
    if isinstance(c, ast.OrC):
        return _OR
    if isinstance(c, ast.AndC) or _is_pair(c):   # `R1 and R2 are blocked` reads as a conjunction
        return _AND
    if isinstance(c, (ast.NotC, ast.Edge)):
        return _UNARY
    return _ATOM


def _cond(c: ast.Cond, need: int) -> str:
    text = _cond_text(c)
    return f"({text})" if _level(c) < need else text


def _cond_text(c: ast.Cond) -> str:
    if isinstance(c, ast.OrC):
        return " or ".join(_cond(a, _AND) for a in c.args)
    if isinstance(c, ast.AndC):
        # A pair needs no parentheses here: the parser joins `R1 and R2 are blocked` back.
        return " and ".join(_cond_text(a) if _is_pair(a) else _cond(a, _UNARY) for a in c.args)
    if isinstance(c, ast.NotC):
        return f"not {_cond(c.arg, _UNARY)}"
    if isinstance(c, ast.Edge):
        return f"{'start' if c.rising else 'end'} of {_cond(c.arg, _UNARY)}"
    if isinstance(c, ast.Paren):
        return f"({_cond(c.arg, _OR)})"
    if isinstance(c, ast.BoolConst):
        return "true" if c.value else "false"
    if isinstance(c, ast.SensorIs):
        return _target(c.sensor)
    if isinstance(c, ast.Blocked):
        past = c.tense == "past"
        if len(c.subjects) == 1:
            return f"{_subject(c.subjects[0])} {'was' if past else 'is'} blocked"
        names = " and ".join(_subject(s) for s in c.subjects)
        return f"{names} {'were' if past else 'are'} blocked"
    verb = _VERB.get((type(c), c.tense))
    if verb is None:
        raise TypeError(f"not a condition: {c!r}")
    what = c.region if isinstance(c, (ast.InRegion, ast.MovingTo)) else \
        c.sensor if isinstance(c, ast.Senses) else c.action
    return f"{_subject(c.subject)} {verb} {_target(what)}"


# ----------------------------------------------------------------------------------- raw LTL

_IFF, _IMP, _LOR, _LAND, _PREFIX, _LATOM = 1, 2, 3, 4, 5, 6
_BINARY = {"<->": (_IFF, _IFF, _IMP), "->": (_IMP, _LOR, _IMP), "|": (_LOR, _LOR, _LAND),
           "&": (_LAND, _LAND, _PREFIX)}   # op -> (own level, lhs needs, rhs needs)


def format_ltl(e: ast.LExpr) -> str:
    """A raw-LTL formula with canonical spacing: `[](a -> next(!b) | c)`."""
    return _ltl(e, _IFF)


def _ltl(e: ast.LExpr, need: int) -> str:
    if isinstance(e, ast.LBinary):
        level, lhs, rhs = _BINARY[e.op]
        text = f"{_ltl(e.lhs, lhs)} {e.op} {_ltl(e.rhs, rhs)}"
    elif isinstance(e, ast.LUnary) and e.op == "next":
        return f"next({_ltl(e.arg, _IFF)})"
    elif isinstance(e, ast.LUnary):
        level = _PREFIX
        arg = _ltl(e.arg, _PREFIX)
        # `[]<>` is one operator: `[]` applied to `<>` needs the space to stay two.
        text = f"{e.op} {arg}" if e.op == "[]" and arg.startswith("<>") else f"{e.op}{arg}"
    else:
        return _ltl_atom(e)
    return f"({text})" if level < need else text


def _lname(e: ast.LName) -> str:
    return ".".join(p.text for p in e.parts)


def _ltl_atom(e: ast.LExpr) -> str:
    if isinstance(e, ast.LParen):
        return f"({_ltl(e.arg, _IFF)})"
    if isinstance(e, ast.LConst):
        return "true" if e.value else "false"
    if isinstance(e, ast.LName):
        return _lname(e)
    if isinstance(e, ast.LIn):
        return f"{e.robot.text} in {e.region.text}"
    if isinstance(e, ast.LTo):
        return f"{e.robot.text} to {e.region.text}"
    raise TypeError(f"not a formula: {e!r}")
