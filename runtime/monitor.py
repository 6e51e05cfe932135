"""The runtime monitor: which environment assumptions an observed step breaks (DESIGN.md §9).

The controller package carries the environment's initial and safety assumptions of the synthesized
spec as formula trees (the `rmc-spec` JSON form of `rmc.compiler.printers.json`, over the user's
variables) with the sentence that explains each. At every discrete step the executor asks which of them
the step (current valuation, next inputs) breaks. A broken assumption does not stop the controller:
the strategy may still answer it (recovery, Sect. 3.2), and the violation is reported either way.

    F = true | false | ["var", name] | ["eq", name, value] | ["not", F] | ["next", F]
      | ["and", F...] | ["or", F...] | ["implies", F, F] | ["iff", F, F]

>>> m = Monitor([Assumption(["implies", ["var", "a"], ["next", ["var", "a"]]], "a stays on")], [])
>>> [a.text for a in m.broken({"a": True}, {"a": False})], m.broken({"a": True}, {"a": True})
(['a stays on'], [])
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence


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
