"""Spec-to-spec passes and the pipeline that runs them (docs/design.md, "Passes").

A pass is a frozen dataclass whose fields are its options and whose `name` is its kebab-case CLI name.
`apply(spec) -> (spec', inverse)`: `inverse` translates valuations of the new spec's variables back to
the old spec's (hiding the variables the pass added), so strategies and counterexamples can be shown
in the user's names. A pipeline is a tuple of passes; observers are callbacks run after each pass.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, Protocol, Sequence

from ..ir import Spec, validate


@dataclass(frozen=True, slots=True)
class Inverse:
    """Maps a valuation of a pass's output spec back to its input spec: added variables are hidden."""

    pass_name: str
    hidden: tuple[str, ...] = ()

    def translate(self, valuation: Mapping[str, object]) -> dict[str, object]:
        return {k: v for k, v in valuation.items() if k not in self.hidden}


class Pass(Protocol):
    name: str

    def apply(self, spec: Spec) -> tuple[Spec, Inverse]: ...


Observer = Callable[[Pass, Spec, Spec], None]


def run_pipeline(spec: Spec, passes: Sequence[Pass], observer: Observer | None = None,
                 ) -> tuple[Spec, tuple[Inverse, ...]]:
    """Run passes in order; each output is checked to be a well-formed GR(1) spec."""
    inverses = []
    for p in passes:
        before = spec
        spec, inverse = p.apply(before)
        problems = validate(spec)
        assert not problems, f"pass {p.name} produced an ill-formed spec: {problems[:3]}"
        inverses.append(inverse)
        if observer is not None:
            observer(p, before, spec)
    return spec, tuple(inverses)


def translate_back(valuation: Mapping[str, object], inverses: Sequence[Inverse]) -> dict[str, object]:
    """Replay the inverses of a pipeline backwards over a valuation of its final spec."""
    out = dict(valuation)
    for inverse in reversed(inverses):
        out = inverse.translate(out)
    return out


BASELINES = ("separation",)


def default_pipeline(baseline: str | None = None, obstacles: int = 0, *,
                     dead_end_wait: bool = False, detour: bool = False) -> tuple[Pass, ...]:
    """`encode-motion` then `add-deadlock-memory` (with its dead-end variant of Eq. (2) when
    `dead_end_wait`, its memory carried into the region a robot backs off into when `detour`); with `baseline="separation"`, `encode-motion` then `separate` with `obstacles`
    modelled dynamic obstacles (Fig. 1a; lower without deadlock inputs)."""
    from .add_deadlock_memory import AddDeadlockMemory
    from .encode_motion import EncodeMotion

    if baseline is None:
        return (EncodeMotion(), AddDeadlockMemory(dead_end_wait=dead_end_wait, detour=detour))
    assert baseline in BASELINES, baseline
    from .separate import Separate

    return (EncodeMotion(), Separate(obstacles))
