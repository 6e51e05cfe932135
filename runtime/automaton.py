"""The synthesized strategy as a controller package carries it: a compact, deterministic data form.

An `Automaton` is the explicit strategy of `rmc.compiler.synth` (a Mealy machine, see its `machine`
module) over the user's variables instead of their bits: every state stores one small integer per
variable (an enumeration's value index, or 0/1 for a Boolean), the index of the system goal it
pursues, and its successors. Stepping it is the executor's job (docs/controller.md): from state s, the next
inputs x' select the one successor whose inputs are x'; that successor's outputs are the commands.

The JSON document (`rmc-automaton`, version 1) holds the variables and four arrays, each as base64 of
zlib-compressed little-endian bytes, so a strategy of tens of thousands of states stays a few MB:

    {"format": "rmc-automaton", "version": 1, "recovery": bool,
     "variables": [{"name": str, "owner": "env" | "sys", "domain": null | [str]}],
     "states": int, "initial": [int], "goals": int,
     "values": A(u2, states × variables), "goal": A(u2, states),
     "offsets": A(u4, states + 1), "successors": A(u4, edges)}

`goals` is the number of system goals (`goal` < `goals`; 1 when the spec has none). Reading checks
every field: each array inflates to exactly the size the header implies (and never further), the
offsets rise from 0 to the number of edges, every index names a state and every code a value of its
variable; anything else raises `integrity.DataError` naming the field.

>>> a = Automaton((Variable("x", "env"), Variable("y", "sys", ("p", "q"))),
...               np.array([[0, 0], [1, 1]]), np.array([0, 0]), np.array([0, 2, 4]),
...               np.array([0, 1, 0, 1]), (0, 1))
>>> a.initial_state({"x": True}), a.successor(0, {"x": True}), a.valuation(1)
(1, 1, {'x': True, 'y': 'q'})
>>> Automaton.loads(a.dumps()) == a
True
"""

from __future__ import annotations

import base64
import json
import zlib
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .integrity import (DataError, MAX_ARRAY_BYTES, array, at, boolean, choice, inflate, integer, obj, parse_json,
                        string, unique)

FORMAT = "rmc-automaton"
VERSION = 1
ENV, SYS = "env", "sys"
_DTYPES = {"values": "<u2", "goal": "<u2", "offsets": "<u4", "successors": "<u4"}
MAX_CODES = 2**16       # values and goal indices are stored as u2
MAX_NAME = 1000         # characters of a variable's name or value


@dataclass(frozen=True)
class Variable:
    """A variable of the strategy: Boolean when `domain` is None, else an enumeration of names."""

    name: str
    owner: str
    domain: tuple[str, ...] | None = None

    def code(self, value: Any) -> int:
        """The stored integer of a value (KeyError for a value outside the domain)."""
        if self.domain is None:
            if not isinstance(value, (bool, np.bool_)):
                raise KeyError(f"{self.name} is Boolean, not {value!r}")
            return int(bool(value))
        try:
            return self.domain.index(value)
        except ValueError:
            raise KeyError(f"{self.name} has no value {value!r} (one of {', '.join(self.domain)})") from None

    def value(self, code: int) -> bool | str:
        return bool(code) if self.domain is None else self.domain[int(code)]


def _pack(a: np.ndarray, dtype: str) -> str:
    return base64.b64encode(zlib.compress(np.ascontiguousarray(a, dtype=dtype).tobytes(), 6)).decode("ascii")


def _unpack(text: Any, dtype: str, count: int, where: str) -> np.ndarray:
    """`count` entries of `dtype`, never inflating more than their size."""
    nbytes = count * np.dtype(dtype).itemsize
    if nbytes > MAX_ARRAY_BYTES:
        raise DataError(f"`{where}` would hold {count} entries ({nbytes} bytes), more than this runtime reads "
                        f"({MAX_ARRAY_BYTES} bytes)")
    return np.frombuffer(inflate(text, nbytes, where), dtype=dtype).astype(np.int64)


def _variable(doc: Any, where: str) -> Variable:
    obj(doc, where, ("name", "owner", "domain"))
    name = string(doc["name"], at(where, "name"), MAX_NAME)
    owner = choice(doc["owner"], at(where, "owner"), (ENV, SYS))
    domain = doc["domain"]
    if domain is not None:
        values = array(domain, at(where, "domain"), max_length=MAX_CODES)
        if not values:
            raise DataError(f"`{at(where, 'domain')}` is empty")
        domain = tuple(string(v, at(at(where, "domain"), i), MAX_NAME) for i, v in enumerate(values))
        unique(domain, at(where, "domain"))
    return Variable(name, owner, domain)


@dataclass(frozen=True, eq=False)
class Automaton:
    """States 0..n-1; `values[s, k]` the code of variable k in state s; the successors of s are
    `successors[offsets[s]:offsets[s+1]]`; `initial` the initial states (one per initial input, or per
    initial state with the robotics semantics). `recovery`: the strategy also answers some inputs that
    break an environment assumption (the compiler's recovery; see `rmc.runtime.monitor`)."""

    variables: tuple[Variable, ...]
    values: np.ndarray
    goal: np.ndarray
    offsets: np.ndarray
    successors: np.ndarray
    initial: tuple[int, ...]
    recovery: bool = False
    goals: int | None = None            # the number of system goals; None: one more than the largest index
    inputs: tuple[int, ...] = field(init=False, repr=False)    # indices of the env variables
    outputs: tuple[int, ...] = field(init=False, repr=False)   # indices of the sys variables
    _index: dict[str, int] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.goals is None:
            object.__setattr__(self, "goals", int(np.max(self.goal)) + 1 if len(self.goal) else 1)
        self._check()
        object.__setattr__(self, "_index", {v.name: k for k, v in enumerate(self.variables)})
        object.__setattr__(self, "inputs", tuple(k for k, v in enumerate(self.variables) if v.owner == ENV))
        object.__setattr__(self, "outputs", tuple(k for k, v in enumerate(self.variables) if v.owner == SYS))

    def _check(self) -> None:
        """The arrays fit together (sizes, offsets, indices, codes within their domains)."""
        n, variables = len(self.goal), self.variables
        unique([v.name for v in variables], "variables")
        if n == 0:
            raise DataError("`states` = 0: the automaton has no state")
        if self.values.shape != (n, len(variables)):
            raise DataError(f"`values` has shape {self.values.shape}, not {(n, len(variables))} "
                            f"({n} states × {len(variables)} variables)")
        if self.offsets.shape != (n + 1,):
            raise DataError(f"`offsets` has {len(self.offsets)} entries, not {n + 1} (one more than the states)")
        if self.offsets[0] != 0:
            raise DataError(f"`offsets[0]` = {int(self.offsets[0])}, not 0")
        falls = np.flatnonzero(np.diff(self.offsets) < 0)
        if len(falls):
            i = int(falls[0])
            raise DataError(f"`offsets[{i + 1}]` = {int(self.offsets[i + 1])} is below `offsets[{i}]` = "
                            f"{int(self.offsets[i])}: offsets must not decrease")
        if self.offsets[-1] != len(self.successors):
            raise DataError(f"`offsets[{n}]` = {int(self.offsets[-1])} is not the number of successors "
                            f"({len(self.successors)})")
        bad = np.flatnonzero((self.successors < 0) | (self.successors >= n))
        if len(bad):
            i = int(bad[0])
            raise DataError(f"`successors[{i}]` = {int(self.successors[i])} is not a state (the automaton has {n})")
        if not self.initial:
            raise DataError("`initial` is empty: the automaton has no initial state")
        for i, s in enumerate(self.initial):
            integer(s, f"initial[{i}]", 0, n, f"is not a state (the automaton has {n})")
        goals = integer(self.goals, "goals", 1, MAX_CODES + 1)
        bad = np.flatnonzero((self.goal < 0) | (self.goal >= goals))
        if len(bad):
            i = int(bad[0])
            raise DataError(f"`goal[{i}]` = {int(self.goal[i])} is not a goal index (the automaton has {goals} "
                            f"goal{'s' if goals > 1 else ''})")
        for k, v in enumerate(variables):
            size = 2 if v.domain is None else len(v.domain)
            column = self.values[:, k]
            bad = np.flatnonzero((column < 0) | (column >= size))
            if len(bad):
                s = int(bad[0])
                kind = "Boolean (0 or 1)" if v.domain is None else f"of {size} values"
                raise DataError(f"`values` has code {int(column[s])} for variable `{v.name}` in state {s}, "
                                f"which is {kind}")

    def __len__(self) -> int:
        return len(self.goal)

    @property
    def edges(self) -> int:
        return len(self.successors)

    def variable(self, name: str) -> Variable:
        return self.variables[self._index[name]]

    def input_codes(self, inputs: Mapping[str, Any]) -> np.ndarray:
        """The codes of a full input valuation, in the automaton's input order."""
        missing = [self.variables[k].name for k in self.inputs if self.variables[k].name not in inputs]
        if missing:
            raise KeyError("no value for input" + ("s " if len(missing) > 1 else " ") + ", ".join(missing))
        return np.array([self.variables[k].code(inputs[self.variables[k].name]) for k in self.inputs])

    def _matching(self, candidates: np.ndarray, inputs: Mapping[str, Any]) -> int | None:
        if len(candidates) == 0:
            return None
        codes = self.input_codes(inputs)
        hit = np.flatnonzero(np.all(self.values[np.ix_(candidates, self.inputs)] == codes, axis=1))
        return int(candidates[hit[0]]) if len(hit) else None

    def initial_state(self, inputs: Mapping[str, Any]) -> int | None:
        """The initial state for these first inputs (the first in order with the robotics semantics)."""
        return self._matching(np.asarray(self.initial, dtype=np.int64), inputs)

    def successor(self, state: int, inputs: Mapping[str, Any]) -> int | None:
        """The successor of `state` that answers the next inputs, or None when the strategy has none."""
        return self._matching(self.successors[self.offsets[state]:self.offsets[state + 1]], inputs)

    def states_with(self, inputs: Mapping[str, Any], goal: int | None = None) -> np.ndarray:
        """All states whose inputs are these, those pursuing `goal` first (each part in state order)."""
        codes = self.input_codes(inputs)
        hit = np.flatnonzero(np.all(self.values[:, list(self.inputs)] == codes, axis=1))
        if goal is not None:
            hit = np.concatenate([hit[self.goal[hit] == goal], hit[self.goal[hit] != goal]])
        return hit

    def successor_states(self, state: int) -> np.ndarray:
        return self.successors[self.offsets[state]:self.offsets[state + 1]]

    def valuation(self, state: int) -> dict[str, bool | str]:
        """Every variable's value in a state, by name."""
        return {v.name: v.value(c) for v, c in zip(self.variables, self.values[state])}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Automaton):
            return NotImplemented
        return (self.variables == other.variables and self.initial == other.initial
                and self.recovery == other.recovery and self.goals == other.goals
                and all(np.array_equal(getattr(self, k), getattr(other, k)) for k in _DTYPES))

    __hash__ = None  # type: ignore[assignment]

    # ------------------------------------------------------------------------------- JSON

    def to_json(self) -> dict[str, Any]:
        doc: dict[str, Any] = {
            "format": FORMAT, "version": VERSION, "recovery": self.recovery, "states": len(self),
            "initial": list(self.initial), "goals": self.goals,
            "variables": [{"name": v.name, "owner": v.owner, "domain": None if v.domain is None else list(v.domain)}
                          for v in self.variables],
        }
        for key, dtype in _DTYPES.items():
            doc[key] = _pack(getattr(self, key), dtype)
        return doc

    @classmethod
    def from_json(cls, doc: Any) -> Automaton:
        """The automaton of a document, every field checked (`integrity.DataError` names the first
        that is wrong); arrays are inflated only up to the size `states` and `offsets` imply."""
        if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("version") != VERSION:
            raise DataError(f"not an {FORMAT} version {VERSION} document")
        obj(doc, "", ("format", "version", "recovery", "variables", "states", "initial", "goals", *_DTYPES))
        variables = tuple(_variable(v, f"variables[{i}]")
                          for i, v in enumerate(array(doc["variables"], "variables", max_length=MAX_CODES)))
        unique([v.name for v in variables], "variables")
        n = integer(doc["states"], "states", 1, MAX_ARRAY_BYTES // 2,
                    f"is not a number of states this runtime reads (1 to {MAX_ARRAY_BYTES // 2 - 1})")
        initial = tuple(integer(s, f"initial[{i}]", 0, n, f"is not a state (the automaton has {n})")
                        for i, s in enumerate(array(doc["initial"], "initial")))
        offsets = _unpack(doc["offsets"], _DTYPES["offsets"], n + 1, "offsets")
        edges = int(offsets[-1])
        if offsets[0] != 0 or np.any(np.diff(offsets) < 0):
            edges = 0       # reported by the checks of the constructor, before successors are read
        arrays = {"values": _unpack(doc["values"], _DTYPES["values"], n * len(variables), "values"),
                  "goal": _unpack(doc["goal"], _DTYPES["goal"], n, "goal"), "offsets": offsets,
                  "successors": _unpack(doc["successors"], _DTYPES["successors"], edges, "successors")
                  if edges else np.zeros(0, dtype=np.int64)}
        arrays["values"] = arrays["values"].reshape(n, len(variables))
        return cls(variables, initial=initial, recovery=boolean(doc["recovery"], "recovery"),
                   goals=integer(doc["goals"], "goals", 1, MAX_CODES + 1), **arrays)

    def dumps(self) -> str:
        """Deterministic JSON text (sorted keys, one trailing newline)."""
        return json.dumps(self.to_json(), sort_keys=True, separators=(",", ":")) + "\n"

    @classmethod
    def loads(cls, text: str | bytes) -> Automaton:
        return cls.from_json(parse_json(text.encode() if isinstance(text, str) else text))
