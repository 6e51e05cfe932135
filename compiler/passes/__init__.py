"""Spec-to-spec passes and the pipeline that runs them (docs/design.md, "Passes").

A pass is a frozen dataclass whose fields are its options and whose `name` is its kebab-case CLI name.
`apply(spec) -> spec'`: the new spec keeps every variable of the old one under its name and records the
pass in `spec.passes`; what a pass adds carries the pass's name in its provenance. A pipeline is a tuple
of passes; observers are callbacks run after each pass.
"""

from __future__ import annotations

from typing import Callable, Protocol, Sequence

from ..ir import Spec, validate


class Pass(Protocol):
    name: str

    def apply(self, spec: Spec) -> Spec: ...


Observer = Callable[[Pass, Spec, Spec], None]


def run_pipeline(spec: Spec, passes: Sequence[Pass], observer: Observer | None = None) -> Spec:
    """Run passes in order; each output is checked to be a well-formed GR(1) spec that keeps every
    variable of its input."""
    for p in passes:
        before = spec
        spec = p.apply(before)
        problems = validate(spec)
        assert not problems, f"pass {p.name} produced an ill-formed spec: {problems[:3]}"
        kept = {v.name for v in spec.variables}
        assert all(v.name in kept for v in before.variables), f"pass {p.name} dropped a variable"
        if observer is not None:
            observer(p, before, spec)
    return spec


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
