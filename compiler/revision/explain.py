"""Mined assumptions in the user's words (Sect. 4.2: "Deadlock should not occur when robot 1 is in the
Hall moving toward the Living Room"), the sentences they protect, and the colour of every transition of
the map (Fig. 3a: green = deadlock allowed, yellow = allowed but not repeatedly (or not while another
robot is in some regions), red = not allowed).

>>> from rmc.compiler.revision.revise import Assumption, MotionState, NEVER
>>> a = Assumption(NEVER, "nao1.blocked", (MotionState("nao1", "hall", "living_room"),), ("nao1",))
>>> sentence(a)
'Deadlock should not occur when nao1 is in the hall moving toward the living room.'
>>> pair = Assumption(NEVER, "nao1.nao2.blocked", (MotionState("nao1", "hall", None),
...                   MotionState("nao2", "kitchen", None)), ("nao1", "nao2"))
>>> sentence(pair)
'nao1 and nao2 should not block each other when nao1 is in the hall and nao2 is in the kitchen.'
"""

from __future__ import annotations

import re

from ..ir import Spec
from .revise import AGAIN, NEVER, Assumption, MotionState, Revision

GREEN, YELLOW, RED = "green", "yellow", "red"


def place(name: str) -> str:
    """A region name as a place in a sentence: `living_room` → "the living room", `G1` → "G1"."""
    if re.fullmatch(r"[a-z][a-z_]*", name):
        return "the " + name.replace("_", " ")
    return name


def _motion(s: MotionState) -> str:
    if s.target is None:
        return f"{s.robot} is in {place(s.region)}"
    if s.target == s.region:
        return f"{s.robot} is waiting in {place(s.region)}"
    return f"{s.robot} is in {place(s.region)} moving toward {place(s.target)}"


def _context(a: Assumption) -> str:
    """", while nao2 is in the hall or the kitchen" for an assumption conditioned on other robots."""
    if not a.context:
        return ""
    parts, unless = [], []
    for robot, regions in a.context:
        outside = [g for g in a.map_regions if g not in regions]
        if len(outside) < len(regions):
            unless.append(f"{robot} is in {_either(outside)}")
        else:
            parts.append(f"{robot} is in {_either(regions)}")
    return (", while " + " and ".join(parts) if parts else "") + (", unless " + " or ".join(unless) if unless else "")


def _either(regions) -> str:
    names = [place(g) for g in regions]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]


def _memory(s: MotionState) -> str:
    """"nao1 has been blocked in the hall" (or backed off into it, with the detour)."""
    return f"{s.robot} has been blocked in {place(s.region)}" + (" or has backed off into it" if s.carried else "")


def sentence(a: Assumption) -> str:
    """One English sentence for a mined assumption."""
    again = " again" if a.kind == AGAIN else ""
    if len(a.concerns) < 2:
        s = a.robots[0]
        text = f"Deadlock should not occur{again} when {_motion(s)}"
        if s.remembers:
            text += f", once {_memory(s)}"
        return text + _context(a) + "."
    first, second = a.concerns
    if len(a.robots) == 2 and a.robots[0].region == a.robots[1].region and a.robots[0].target is None:
        where = f"{first} and {second} are both in {place(a.robots[0].region)}"
    else:
        where = " and ".join(_motion(s) for s in a.robots)
    text = f"{first} and {second} should not block each other{again} when {where}"
    memories = [_memory(s) for s in a.robots if s.remembers]
    if memories:
        text += ", once " + " and ".join(memories)
    return text + _context(a) + "."


def protected_sentences(a: Assumption, spec: Spec) -> list[str]:
    """The mission sentences of the goals an assumption protects (their source text, or their note)."""
    out = []
    for j in a.goals:
        if j >= len(spec.sys_liveness):
            continue
        p = spec.sys_liveness[j].provenance
        text = " ".join(p.span.text.split()) if p.span is not None else p.note
        if text and text not in out:
            out.append(text)
    return out


def transition_colours(revision: Revision, spec: Spec) -> dict[tuple[str, str, str], str]:
    """Every (robot, region, target) with target ∈ Adj(region): red when the environment may never
    block it, yellow when it may block it in part (only before the robot remembers a deadlock there,
    or only while another robot is elsewhere), else green. Pairwise assumptions colour the transitions
    of both robots."""
    m = spec.motion
    colours = {(r.name, alpha, beta): GREEN for r in m.robots for alpha in m.regions for beta in m.slots(alpha)}
    rank = {GREEN: 0, YELLOW: 1, RED: 2}
    for a in revision.assumptions:
        for s in a.robots:
            colour = RED if a.kind == NEVER and not a.context else YELLOW
            # an assumption on two robots' regions holds whatever they head for
            for beta in m.slots(s.region) if s.target is None else (s.target,):
                key = (s.robot, s.region, beta)
                if rank[colour] > rank[colours[key]]:
                    colours[key] = colour
    return colours


def forbidden_fields(revision: Revision) -> dict:
    """`forbidden_fraction` (`revise.Forbidden.fraction`, None when unrealizable), and the
    (robot, transition) pairs it is taken over (`forbidden_pairs`: in all, and forbidden somewhere)."""
    f = revision.forbidden
    if f is None:
        return {"forbidden_fraction": None}
    return {"forbidden_fraction": round(f.fraction, 4), "forbidden_pairs": {"pairs": f.pairs, "touched": f.touched}}


def revision_summary(revision: Revision, spec: Spec) -> dict:
    """The JSON form of a revision: `realizable`, `realizable_before_revision`, `iterations`,
    `revisions` (each with `text`, `robot`, `region`, `target` (null for two robots' regions), `kind`,
    `input`, `robots`, `protects`, `ltl`), and the problem when there is one."""
    from ..printers.ltl import format_expr

    revisions = []
    for a in revision.assumptions:
        first = a.robots[0]
        revisions.append({
            "text": sentence(a),
            "kind": a.kind,
            "input": a.blocked,
            "robot": first.robot if len(a.robots) == 1 else [s.robot for s in a.robots],
            "region": first.region,
            "target": first.target,
            "robots": [{"robot": s.robot, "region": s.region, "target": s.target, "remembers": s.remembers}
                       for s in a.robots],
            "context": [{"robot": robot, "regions": list(regions)} for robot, regions in a.context],
            "protects": protected_sentences(a, spec),
            "ltl": f"[]({format_expr(a.expr(spec))})",
        })
    out = {
        "realizable": revision.realizable,
        "realizable_before_revision": revision.realizable_before,
        "iterations": revision.iterations,
        "revisions": revisions,
        "pruned": len(revision.pruned),
        "rejected": len(revision.rejected),
        "revision_seconds": round(revision.seconds, 3),
        **forbidden_fields(revision),
    }
    if revision.problem is not None:
        out["problem"] = {"code": revision.problem.code, "message": revision.problem.message}
    return out
