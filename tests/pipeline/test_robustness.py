"""Fuzz-style properties: mutated examples never produce anything but diagnostics (exit 0 or 1)."""

from __future__ import annotations

import random
import shutil

from hypothesis import HealthCheck, given, settings, strategies as st

from rmc.compiler.cli import main
from conftest import EXAMPLES

WORDS = ["robot", "is", "a", "in", "and", "not", "if", "then", "(", ")", ",", ".", "#", '"', "ltl",
         "sys", "env", "safety:", "[]", "<>", "next", "->", "box", "(0, 0)", "region", "map", "-",
         "1e9", "0", "nan", "each", "robot", "patrols", "visits", "stays", "there", "é", "\t", "\n"]


def mutate(text: str, seed: int, count: int) -> str:
    rng = random.Random(seed)
    tokens = text.split(" ")
    for _ in range(count):
        op = rng.randrange(5)
        i = rng.randrange(len(tokens)) if tokens else 0
        if op == 0 and tokens:
            del tokens[i]
        elif op == 1:
            tokens.insert(i, rng.choice(WORDS))
        elif op == 2 and tokens:
            tokens.insert(i, tokens[rng.randrange(len(tokens))])
        elif op == 3 and len(tokens) > 1:
            j = rng.randrange(len(tokens))
            tokens[i], tokens[j] = tokens[j], tokens[i]
        elif tokens:
            t = tokens[i]
            k = rng.randrange(len(t) + 1)
            tokens[i] = t[:k] + rng.choice(["", "x", "(", ")", "\n", "#", "9"]) + t[k + 1:]
    return " ".join(tokens)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(example=st.sampled_from(sorted(p.name for p in EXAMPLES.iterdir() if p.is_dir())),
       which=st.sampled_from(["rml", "rmap"]), seed=st.integers(0, 2**32), count=st.integers(1, 6))
def test_mutated_examples_give_diagnostics_only(tmp_path_factory, capsys, example, which, seed, count):
    folder = tmp_path_factory.mktemp("fuzz")
    for f in (EXAMPLES / example).iterdir():
        shutil.copy(f, folder / f.name)
    target = next(folder.glob(f"*.{which}"))
    target.write_text(mutate(target.read_text(), seed, count))
    mission = next(folder.glob("*.rml"))
    for argv in (["check", str(mission), "--no-revision"], ["fmt", str(target)], ["export", str(mission), "--format", "slugsin"]):
        code = main(argv)
        _, err = capsys.readouterr()
        assert code in (0, 1), f"exit {code} for {argv}:\n{err}"
        assert "Traceback" not in err and "internal error" not in err, err
