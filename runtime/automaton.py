"""The synthesized strategy as a controller package carries it: a compact, deterministic data form.

An `Automaton` is the explicit strategy of `rmc.compiler.synth` (a Mealy machine, see its `machine`
module) over the user's variables instead of their bits: every state stores one small integer per
variable (an enumeration's value index, or 0/1 for a Boolean), the index of the system goal it
pursues, and its successors. Stepping it is the executor's job (DESIGN.md §9): from state s, the next
inputs x' select the one successor whose inputs are x'; that successor's outputs are the commands.

The JSON document (`rmc-automaton`, version 1) holds the variables and four arrays, each as base64 of
zlib-compressed little-endian bytes, so a strategy of tens of thousands of states stays a few MB:

    {"format": "rmc-automaton", "version": 1, "recovery": bool,
     "variables": [{"name": str, "owner": "env" | "sys", "domain": null | [str]}],
     "states": int, "initial": [int],
     "values": A(u2, states × variables), "goal": A(u2, states),
     "offsets": A(u4, states + 1), "successors": A(u4, edges)}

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

FORMAT = "rmc-automaton"
VERSION = 1
ENV, SYS = "env", "sys"
_DTYPES = {"values": "<u2", "goal": "<u2", "offsets": "<u4", "successors": "<u4"}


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
    return base64.b64encode(zlib.compress(np.ascontiguousarray(a, dtype=dtype).tobytes(), 9)).decode("ascii")


def _unpack(text: str, dtype: str) -> np.ndarray:
    return np.frombuffer(zlib.decompress(base64.b64decode(text)), dtype=dtype).astype(np.int64)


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
    inputs: tuple[int, ...] = field(init=False, repr=False)    # indices of the env variables
    outputs: tuple[int, ...] = field(init=False, repr=False)   # indices of the sys variables
    _index: dict[str, int] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = len(self.goal)
        assert self.values.shape == (n, len(self.variables)), (self.values.shape, n)
        assert len(self.offsets) == n + 1 and self.offsets[-1] == len(self.successors)
        assert all(0 <= s < n for s in self.initial)
        object.__setattr__(self, "_index", {v.name: k for k, v in enumerate(self.variables)})
        object.__setattr__(self, "inputs", tuple(k for k, v in enumerate(self.variables) if v.owner == ENV))
        object.__setattr__(self, "outputs", tuple(k for k, v in enumerate(self.variables) if v.owner == SYS))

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
                and self.recovery == other.recovery
                and all(np.array_equal(getattr(self, k), getattr(other, k)) for k in _DTYPES))

    __hash__ = None  # type: ignore[assignment]

    # ------------------------------------------------------------------------------- JSON

    def to_json(self) -> dict[str, Any]:
        doc: dict[str, Any] = {
            "format": FORMAT, "version": VERSION, "recovery": self.recovery, "states": len(self),
            "initial": list(self.initial),
            "variables": [{"name": v.name, "owner": v.owner, "domain": None if v.domain is None else list(v.domain)}
                          for v in self.variables],
        }
        for key, dtype in _DTYPES.items():
            doc[key] = _pack(getattr(self, key), dtype)
        return doc

    @classmethod
    def from_json(cls, doc: Mapping[str, Any]) -> Automaton:
        if doc.get("format") != FORMAT or doc.get("version") != VERSION:
            raise ValueError(f"not an {FORMAT} version {VERSION} document")
        variables = tuple(Variable(v["name"], v["owner"], None if v["domain"] is None else tuple(v["domain"]))
                          for v in doc["variables"])
        arrays = {key: _unpack(doc[key], dtype) for key, dtype in _DTYPES.items()}
        arrays["values"] = arrays["values"].reshape(int(doc["states"]), len(variables))
        return cls(variables, initial=tuple(int(s) for s in doc["initial"]), recovery=bool(doc["recovery"]),
                   **arrays)

    def dumps(self) -> str:
        """Deterministic JSON text (sorted keys, one trailing newline)."""
        return json.dumps(self.to_json(), sort_keys=True, separators=(",", ":")) + "\n"

    @classmethod
    def loads(cls, text: str) -> Automaton:
        return cls.from_json(json.loads(text))
