"""Explicit strategies and counterstrategies: the documented result of GR(1) synthesis (docs/synthesis.md).

Both are a `Machine` over the Boolean (bit-encoded) spec that was solved: `Machine.spec` is that spec
(`rmc.compiler.encoding.encode_spec` of the user's spec), `inputs` and `outputs` are its variables in
declaration order, and every `Node.valuation` gives the current value of `inputs + outputs`, in that
order. Decode a valuation to the user's names with `Machine.assignment` and
`rmc.compiler.encoding.decode_valuation`.

**Strategy** (`kind == "strategy"`, the system's winning Mealy machine, as slugs's explicit strategy).
A node is a state (x, y) plus the memory `rank == (j,)`: the index of the system goal it pursues.
For every next input x' with ρe(x, y, x') the node has exactly one successor whose inputs are x', and
every successor (x', y') satisfies ρs(x, y, x', y'). Initial nodes satisfy θe ∧ θs; with the default
semantics there is one for every x ⊨ θe, with `robotics_init` there is one for every (x, y) ⊨ θe ∧ θs.
Every infinite run that satisfies all environment goals satisfies all system goals. A strategy with
`recovery` also has successors for some inputs that ρe forbids (at most one per input, each legal for
ρs): the answers to an environment that breaks an assumption it was asked to keep (the mined ones of
Algorithm 1); runs that break assumptions infinitely often carry no guarantee.

**Counterstrategy** (`kind == "counterstrategy"`, the environment's winning strategy, as slugs's
`--counterStrategy`). A node is a state (x, y) plus `rank == (j, i, r)`: the system goal j the
environment keeps from being met, the environment goal i it heads for, and r, the node's distance in the
attractor that brings the play to i (0 for nodes where the environment has no further obligation, such
as dead ends). `env_move` is the next input x' the environment chooses, with ρe(x, y, x'); the
successors are *all* states (x', y') with ρs(x, y, x', y'). A node with an `env_move` but no successor
is a dead end for the system (it has no legal answer), where the environment wins. With the default
semantics the initial nodes are all (x0, y) ⊨ θs for one x0 ⊨ θe (`initial_input`, possibly with no
node when no y satisfies θs); with `robotics_init`, one (x0, y0) ⊨ θe ∧ θs. Every infinite run
satisfies all environment goals and misses some system goal forever.

Liveness goals may mention next-state variables; they are then judged on the edges of the machine.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..ir import Spec

STRATEGY = "strategy"
COUNTERSTRATEGY = "counterstrategy"


@dataclass(frozen=True, slots=True)
class Node:
    valuation: tuple[bool, ...]
    rank: tuple[int, ...]
    successors: tuple[int, ...]
    env_move: tuple[bool, ...] | None = None   # counterstrategies only: the chosen next inputs


@dataclass(frozen=True, eq=False)
class NodeArrays:
    """A machine's nodes as arrays: node k has the bits `valuations[k]` (inputs + outputs, bool), the
    rank `ranks[k]` and the successors `successors[offsets[k]:offsets[k + 1]]`."""

    valuations: np.ndarray   # bool, (nodes, bits)
    ranks: np.ndarray        # int64, (nodes, rank length)
    offsets: np.ndarray      # int64, (nodes + 1,)
    successors: np.ndarray   # int64, (edges,)

    @property
    def sources(self) -> np.ndarray:
        """The node each entry of `successors` leaves from."""
        return np.repeat(np.arange(len(self.valuations)), np.diff(self.offsets))


class NodeTable(Sequence):
    """The nodes of a machine kept as `NodeArrays` (a strategy of millions of transitions), each `Node`
    made when it is read; equal to the tuple of its nodes."""

    def __init__(self, arrays: NodeArrays):
        self.arrays = arrays
        self._nodes: tuple[Node, ...] | None = None

    def __len__(self) -> int:
        return len(self.arrays.valuations)

    def __getitem__(self, k):
        if self._nodes is not None or isinstance(k, slice):
            return self.nodes()[k]
        a = self.arrays
        k = range(len(self))[k]
        return Node(tuple(a.valuations[k].tolist()), tuple(a.ranks[k].tolist()),
                    tuple(a.successors[a.offsets[k]:a.offsets[k + 1]].tolist()))

    def __iter__(self):
        return iter(self.nodes())

    def nodes(self) -> tuple[Node, ...]:
        if self._nodes is None:
            a = self.arrays
            valuations = [tuple(v) for v in a.valuations.tolist()]
            ranks = [tuple(r) for r in a.ranks.tolist()]
            successors = a.successors.tolist()
            bounds = a.offsets.tolist()
            self._nodes = tuple(Node(valuations[k], ranks[k], tuple(successors[bounds[k]:bounds[k + 1]]))
                                for k in range(len(self)))
        return self._nodes

    def __eq__(self, other) -> bool:
        return isinstance(other, Sequence) and tuple(self) == tuple(other)

    def __hash__(self) -> int:
        return hash(self.nodes())


def node_arrays(machine: Machine) -> NodeArrays:
    """The nodes of `machine` as arrays (without making a `Node` when the machine keeps them so)."""
    nodes = machine.nodes
    if isinstance(nodes, NodeTable):
        return nodes.arrays
    n, width = len(nodes), len(machine.variables)
    valuations = np.array([node.valuation for node in nodes], dtype=bool).reshape(n, width)
    ranks = np.array([node.rank for node in nodes], dtype=np.int64).reshape(n, len(nodes[0].rank) if n else 0)
    counts = np.array([len(node.successors) for node in nodes], dtype=np.int64)
    offsets = np.concatenate(([0], np.cumsum(counts))).astype(np.int64)
    successors = np.array([s for node in nodes for s in node.successors], dtype=np.int64)
    return NodeArrays(valuations, ranks, offsets, successors)


@dataclass(frozen=True, slots=True)
class Machine:
    kind: str
    spec: Spec
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    nodes: tuple[Node, ...] | NodeTable
    initial: tuple[int, ...]
    robotics_init: bool = False
    initial_input: tuple[bool, ...] | None = None   # counterstrategies, default semantics
    recovery: bool = False                          # strategies: also answers some forbidden inputs

    def __post_init__(self) -> None:
        assert self.kind in (STRATEGY, COUNTERSTRATEGY), self.kind
        width = len(self.inputs) + len(self.outputs)
        count = len(self.nodes)
        if isinstance(self.nodes, NodeTable):
            a = self.nodes.arrays
            assert a.valuations.shape == (count, width), (a.valuations.shape, width)
            assert len(a.ranks) == count and len(a.offsets) == count + 1 and a.offsets[-1] == len(a.successors)
            assert not a.successors.size or (a.successors.min() >= 0 and a.successors.max() < count)
            return
        for n in self.nodes:
            assert len(n.valuation) == width, (len(n.valuation), width)
            assert not n.successors or (min(n.successors) >= 0 and max(n.successors) < count), n

    @property
    def variables(self) -> tuple[str, ...]:
        return self.inputs + self.outputs

    def assignment(self, index: int) -> dict[str, bool]:
        """The current values of all bits at a node, by name."""
        return dict(zip(self.variables, self.nodes[index].valuation))

    def __len__(self) -> int:
        return len(self.nodes)


# Explicit machines beyond these sizes are not listed (their nodes alone would need gigabytes).
MAX_STATES = 1_000_000
MAX_EDGES = 10 * MAX_STATES


class MachineTooLarge(Exception):
    """An explicit machine would exceed `MAX_STATES` states or `MAX_EDGES` transitions.

    `states` and `edges` are the sizes found so far (for a counterstrategy, lower bounds)."""

    def __init__(self, kind: str, states: int, edges: int, max_states: int, max_edges: int):
        self.kind, self.states, self.edges = kind, states, edges
        self.max_states, self.max_edges = max_states, max_edges
        super().__init__(f"the explicit {kind} has at least {states:,} states and {edges:,} "
                         f"transitions, beyond the limit of "
                         f"{max_states:,} states and {max_edges:,} transitions")
