"""The IR's one traversal (`ir.fold`) and what is built on it: evaluation, the binary encoding's
rebuild, the BDD and z3 translations."""

from __future__ import annotations

import pytest

from rmc.compiler.ir import And, Const, Eq, Iff, Implies, Next, Not, Or, Var, evaluate, fold


def test_a_shared_subexpression_is_visited_once_per_context():
    shared = And((Var("a"), Var("b")))
    root = Or((shared, Not(shared), Next(shared), Implies(shared, Next(shared))))
    seen: list[tuple[type, bool]] = []
    fold(root, lambda node, primed, _k: seen.append((type(node), primed)))
    assert seen.count((And, False)) == 1 and seen.count((And, True)) == 1
    assert seen.count((Var, False)) == 2 and seen.count((Var, True)) == 2    # a and b, in each context


def test_children_come_in_order_and_next_primes_its_child():
    root = Implies(Var("a"), Next(Iff(Var("b"), Const(True))))

    def show(node, primed, k):
        if isinstance(node, Var):
            return node.name + ("'" if primed else "")
        if isinstance(node, Const):
            return str(node.value)
        return f"{type(node).__name__}({', '.join(k)})"

    assert fold(root, show) == "Implies(a, Next(Iff(b', True)))"


def test_fold_is_iterative_on_deep_and_wide_formulas():
    deep = Var("a")
    for _ in range(50_000):
        deep = Not(deep)
    assert evaluate(deep, {"a": True}) is True
    wide = And(tuple(Var(f"v{k}") for k in range(50_000)))
    assert fold(wide, lambda node, _p, k: len(k) if k else 1) == 50_000


def test_a_dag_with_an_exponential_tree_expansion_folds_in_linear_time():
    node = Var("a")
    for _ in range(200):                  # 2^200 paths, 201 distinct nodes
        node = And((node, node))
    calls = []
    assert fold(node, lambda n, _p, k: calls.append(n) or (all(k) if k else True)) is True
    assert len(calls) == 201


def test_evaluate_reads_the_following_state_under_next_and_refuses_it_twice():
    e = And((Eq("r", "hall"), Next(Eq("r", "kitchen")), Not(Var("x"))))
    assert evaluate(e, {"r": "hall", "x": False}, {"r": "kitchen", "x": True})
    assert not evaluate(e, {"r": "hall", "x": False}, {"r": "hall", "x": True})
    with pytest.raises(AssertionError, match="following state"):
        evaluate(Next(Var("x")), {"x": True})
    with pytest.raises(AssertionError, match="nested twice"):
        evaluate(Next(Next(Var("x"))), {"x": True}, {"x": True})


def test_the_bdd_and_z3_translations_agree_with_evaluation_on_a_shared_formula():
    from itertools import product

    import z3

    from rmc.compiler.revision.consistency import _translate
    from rmc.compiler.synth.bdd import _Translator
    from rmc.compiler.synth.cudd import cudd

    shared = Or((Var("a"), Next(Var("b"))))
    e = Iff(And((shared, Not(Var("b")))), Implies(shared, Next(Var("a"))))
    bdd = cudd.BDD()
    names = {}
    for v in ("a", "b"):
        bdd.declare(v, v + "'")
        names[v] = (v, v + "'")
    u = _Translator(bdd, names).expr(e)
    ctx = z3.Context()
    cur = {v: z3.Bool(v, ctx) for v in "ab"}
    nxt = {v: z3.Bool(v + "'", ctx) for v in "ab"}
    term = _translate(e, cur, nxt, z3, ctx)
    for a, b, a2, b2 in product((False, True), repeat=4):
        truth = evaluate(e, {"a": a, "b": b}, {"a": a2, "b": b2})
        assert (bdd.let({"a": a, "b": b, "a'": a2, "b'": b2}, u) == bdd.true) == truth
        values = [(cur["a"], z3.BoolVal(a, ctx)), (cur["b"], z3.BoolVal(b, ctx)),
                  (nxt["a"], z3.BoolVal(a2, ctx)), (nxt["b"], z3.BoolVal(b2, ctx))]
        assert z3.is_true(z3.simplify(z3.substitute(term, *values))) == truth
