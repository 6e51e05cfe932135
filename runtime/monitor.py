"""The runtime monitor: which environment assumptions an observed step breaks (docs/controller.md).

The controller package carries the environment's initial and safety assumptions of the synthesized
spec as formula trees (the `rmc-spec` JSON form of `rmc.compiler.printers.json`, over the user's
variables) with the sentence that explains each. At every discrete step the executor asks which of them
the step (current valuation, next inputs) breaks. A broken assumption does not stop the controller:
the strategy may still answer it (recovery, Sect. 3.2), and the violation is reported either way.

    F = true | false | ["var", name] | ["eq", name, value] | ["not", F] | ["next", F]
      | ["and", F...] | ["or", F...] | ["implies", F, F] | ["iff", F, F]

A package's trees are checked before use (`check`): well-formed, no deeper than `MAX_DEPTH`, over
the automaton's variables (a Boolean under `var`, a value of an enumeration under `eq`), and over
the inputs only where the monitor sees inputs only (initial assumptions, and under `next`).

>>> m = Monitor([Assumption(["implies", ["var", "a"], ["next", ["var", "a"]]], "a stays on")], [])
>>> [a.text for a in m.broken({"a": True}, {"a": False})], m.broken({"a": True}, {"a": True})
(['a stays on'], [])
>>> check(["next", ["eq", "a", "on"]], {"a": ("env", None)}, "safety[0].formula", initial=False)
Traceback (most recent call last):
...
rmc.runtime.integrity.DataError: `safety[0].formula[1]`: `a` is Boolean: `eq` needs an enumeration
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from .integrity import DataError, MAX_TEXT, array, at, obj, show, string

MAX_DEPTH = 200        # nesting of a formula tree (evaluation recurses)
_ARITY = {"not": 1, "next": 1, "implies": 2, "iff": 2}


@dataclass(frozen=True)
class Assumption:
    """An environment assumption: its formula tree and what it says (with where it comes from)."""

    formula: Any
    text: str
    where: str = ""

    def to_json(self) -> dict[str, Any]:
        return {"formula": self.formula, "text": self.text, "where": self.where}

    @classmethod
    def from_json(cls, doc: Mapping[str, Any]) -> Assumption:
        return cls(doc["formula"], doc["text"], doc.get("where", ""))


def check(formula: Any, variables: Mapping[str, tuple[str, tuple[str, ...] | None]], where: str, *,
          initial: bool) -> None:
    """Raise `DataError` unless `formula` is a tree `evaluate` can judge on what the monitor passes it:
    `variables` maps each name to (owner, domain or None); an initial assumption, and the argument of
    `next`, see the inputs ("env" variables) only."""
    stack: list[tuple[Any, str, int, bool]] = [(formula, where, 0, initial)]
    while stack:
        f, here, depth, inputs_only = stack.pop()
        if f is True or f is False:
            continue
        if depth > MAX_DEPTH:
            raise DataError(f"`{here}` nests deeper than {MAX_DEPTH} operators")
        if not isinstance(f, list) or not f or not isinstance(f[0], str):
            raise DataError(f"`{here}` = {show(f)} is not a formula")
        op, args = f[0], f[1:]
        if op in ("var", "eq"):
            array(f, here, 2 if op == "var" else 3)
            name = f[1]
            if not isinstance(name, str) or name not in variables:
                raise DataError(f"`{here}`: {show(name)} is not a variable of the automaton")
            owner, domain = variables[name]
            if inputs_only and owner != "env":
                raise DataError(f"`{here}`: `{name}` is an output, which the monitor does not see here")
            if op == "var" and domain is not None:
                raise DataError(f"`{here}`: `{name}` is not Boolean: `var` needs a Boolean")
            if op == "eq":
                if domain is None:
                    raise DataError(f"`{here}`: `{name}` is Boolean: `eq` needs an enumeration")
                if f[2] not in domain:
                    raise DataError(f"`{here}`: {show(f[2])} is not a value of `{name}`")
            continue
        if op in _ARITY:
            array(f, here, 1 + _ARITY[op])
        elif op not in ("and", "or"):
            raise DataError(f"`{here}`: {show(op)} is not an operator of a formula tree")
        if op == "next" and (initial or inputs_only):
            raise DataError(f"`{here}`: `next` " + ("in an initial assumption" if initial else "inside `next`"))
        for i, a in enumerate(args):
            stack.append((a, at(here, i + 1), depth + 1, inputs_only or op == "next"))


def assumptions_from_json(doc: Any, variables: Mapping[str, tuple[str, tuple[str, ...] | None]]
                          ) -> tuple[list[Assumption], list[Assumption]]:
    """The (safety, initial) assumptions of a package's `assumptions.json`, every tree checked."""
    obj(doc, "", ("initial", "safety"))
    out: dict[str, list[Assumption]] = {}
    for section in ("safety", "initial"):
        items = []
        for i, a in enumerate(array(doc[section], section)):
            here = at(section, i)
            obj(a, here, ("formula", "text", "where"))
            check(a["formula"], variables, at(here, "formula"), initial=section == "initial")
            items.append(Assumption(a["formula"], string(a["text"], at(here, "text"), MAX_TEXT),
                                    string(a["where"], at(here, "where"), MAX_TEXT)))
        out[section] = items
    return out["safety"], out["initial"]


def evaluate(formula: Any, now: Mapping[str, Any], nxt: Mapping[str, Any] | None = None) -> bool:
    """The truth of a formula tree on a valuation and, under `next`, on the next one."""
    if formula is True or formula is False:
        return formula
    op = formula[0]
    if op == "var":
        return bool(now[formula[1]])
    if op == "eq":
        return now[formula[1]] == formula[2]
    if op == "next":
        if nxt is None:
            raise ValueError("`next` in a formula evaluated on one state")
        return evaluate(formula[1], nxt, None)
    args = formula[1:]
    if op == "not":
        return not evaluate(args[0], now, nxt)
    if op == "and":
        return all(evaluate(a, now, nxt) for a in args)
    if op == "or":
        return any(evaluate(a, now, nxt) for a in args)
    if op == "implies":
        return not evaluate(args[0], now, nxt) or evaluate(args[1], now, nxt)
    if op == "iff":
        return evaluate(args[0], now, nxt) == evaluate(args[1], now, nxt)
    raise ValueError(f"unknown operator {op!r} in a formula tree")


class Monitor:
    """Checks observed steps against the environment's initial and safety assumptions."""

    def __init__(self, safety: Sequence[Assumption], initial: Sequence[Assumption]):
        self.safety = tuple(safety)
        self.initial = tuple(initial)

    def broken_initially(self, first: Mapping[str, Any]) -> list[Assumption]:
        """The initial assumptions the first observed inputs break (outputs are not looked at)."""
        return [a for a in self.initial if not evaluate(a.formula, first)]

    def broken(self, now: Mapping[str, Any], nxt: Mapping[str, Any]) -> list[Assumption]:
        """The safety assumptions that the step from valuation `now` (inputs and outputs) to the next
        inputs `nxt` breaks. Safety assumptions speak of next inputs only, so `nxt` needs no outputs."""
        return [a for a in self.safety if not evaluate(a.formula, now, nxt)]
