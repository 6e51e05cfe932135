"""Turning lark's syntax errors into rustc-style diagnostics (E0001, E0002, E0003, E0005).

The message says what was expected in words ("expected a region name after `goes to`"), from the
terminals the parser state accepts, the keyword the name follows (`forms.NAME_ROLES`) and the table of
known mistakes (`forms.MISTAKES`). The help names the closest form of `forms.MISSION_FORMS` /
`forms.MAP_FORMS`.
"""

from __future__ import annotations

import difflib
import re
from typing import Callable, Iterable, Sequence

from lark import Lark, Token
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken
from lark.lexer import PatternStr

from ...diagnostics import Diagnostic, Label, Source
from .forms import CONDITION_FORMS, FORMULA_FORMS, MAP_FORMS, MISSION_FORMS, MISTAKES, NAME_ROLES, Mistake

_CONDITION_START = frozenset({"not", "start", "end", "(", "true", "false", "any", "all", "each", "every",
                              "NAME"})
_FORMULA_START = frozenset({"!", "[]", "[]<>", "<>", "next", "(", "true", "false", "NAME"})
_CONDITION_VERBS = frozenset({"is", "was", "senses", "sensed", "has", "had"})
_LTL_OPERATORS = frozenset({"&", "|", "->", "<->"})
# Keywords always followed by the same words, shown whole in "expected ..." messages.
_PHRASES = {"infinitely": "infinitely often", "moving": "moving to", "stays": "stays there",
            "eventually": "eventually visits", "goes": "goes to", "dynamic": "dynamic obstacles",
            "only": "only if", "starting": "starting in", "use": "use map"}
_MAP_WORDS = frozenset({"map", "dimension", "boundary", "region", "obstacle", "connect", "disconnect"})
_MISSION_WORDS = frozenset({"mission", "use", "robot", "robots", "sensor", "action", "group", "model",
                            "dynamic", "if", "always", "never", "infinitely", "assume", "ltl"})
_SHAPES = frozenset({"box", "polygon", "polyhedron", "mesh"})
_VERBS = ("patrols", "visits", "avoids", "goes to", "does")


class ErrorContext:
    """What the error reporting needs to know about one grammar (built once per grammar)."""

    def __init__(self, kind: str, lark: Lark, parse_chunk: Callable):
        self.kind = kind
        self.forms = MISSION_FORMS if kind == "mission" else MAP_FORMS
        self.literals = {t.name: t.pattern.value for t in lark.terminals if isinstance(t.pattern, PatternStr)}
        texts = self.forms + (CONDITION_FORMS + FORMULA_FORMS if kind == "mission" else ())
        order = [w for form in texts for w in _words(form) if w.isalpha() and w.islower()]
        order += sorted(v for v in self.literals.values() if v.isalpha())
        self.keywords: dict[str, int] = {}   # keyword -> rank, for ties between corrections
        for w in order:
            self.keywords.setdefault(w, len(self.keywords))
        # Only the statement forms' own keywords count for the closest form: condition words are COND.
        self.form_keywords = {w: self.keywords[w] for form in self.forms for w in _words(form) if w.islower()}
        self.form_shapes = [(form, _shape_of(_words(form), self.form_keywords, is_form=True))
                            for form in self.forms]
        self._parse_chunk = parse_chunk
        self._mistakes: tuple[dict, dict] | None = None

    def symbols(self, terminals: Iterable[str]) -> set[str]:
        """Terminal names as the user sees them: `is` for IS, `(` for LPAR; NAME, NUMBER, $END kept."""
        return {self.literals.get(t, t) for t in terminals}

    def mistakes(self) -> tuple[dict, dict]:
        """(state, accepted, token type) -> Mistake and (state, accepted) -> Mistake, from the examples."""
        if self._mistakes is None:
            exact: dict = {}
            by_state: dict = {}
            for mistake in MISTAKES:
                if mistake.kind != self.kind:
                    continue
                for example in mistake.examples:
                    failure = self._parse_chunk(example)
                    assert isinstance(failure, Failure) and isinstance(failure.error, UnexpectedToken), example
                    key = (failure.state, failure.accepts)
                    exact.setdefault(key + (failure.error.token.type,), mistake)
                    by_state.setdefault(key, mistake)
            self._mistakes = (exact, by_state)
        return self._mistakes


class Failure:
    """A failed parse of one statement: the lark error, the tokens before it and the parser state."""

    def __init__(self, error: UnexpectedInput, tokens: Sequence[Token], state=None, accepts=frozenset()):
        self.error = error
        self.tokens = tokens
        self.state = state
        self.accepts = accepts


def diagnose(ctx: ErrorContext, source: Source, base: int, text: str, failure: Failure) -> Diagnostic:
    """The diagnostic for a statement (of `text`, at offset `base` of `source`) that did not parse."""
    err = failure.error
    if isinstance(err, UnexpectedCharacters):
        pos = err.pos_in_stream
        if ctx.kind == "map" and text[pos] in "+-.":
            return Diagnostic.error("E0005", f"malformed number `{text[pos]}`",
                                    Label(source.span(base + pos, base + pos + 1), "not a number"),
                                    help="numbers are decimals such as `3`, `-1.5` or `0.25`")
        return _bad_character(source, base + pos, text[pos])
    assert isinstance(err, UnexpectedToken), err
    tok = err.token
    at_end = tok.type == "$END"
    before = list(failure.tokens) if at_end else [t for t in failure.tokens if t.start_pos < tok.start_pos]
    if at_end:
        pos = base + (before[-1].end_pos if before else 0)
        span = source.span(pos, pos)
    else:
        span = source.span(base + tok.start_pos, base + tok.end_pos)
    accepts = ctx.symbols(failure.accepts)
    best_form = closest_form(ctx, text)

    if _is_unknown_sentence(ctx, before):
        return _unknown_sentence(ctx, span, tok, before, best_form)

    found = "the statement ends here" if at_end else f"unexpected {_describe_token(ctx, tok)}"
    notes = ()
    if before and before[-1].type == "NAME" and str(before[-1]) in accepts:
        notes = (f"`{before[-1]}` is read as a name here",)
    if before and tok.type != "$END" and before[-1].type == "NUMBER" and tok.start_pos == before[-1].end_pos \
            and str(tok) not in ",)":
        bad = source.span(base + before[-1].start_pos, base + tok.end_pos)
        return Diagnostic.error("E0005", f"malformed number `{bad.text}`", Label(bad, "not a number"),
                                help="numbers are decimals such as `3`, `-1.5` or `0.25`")
    misspelt = None
    if tok.type == "NAME":
        misspelt = _correct(str(tok), {s: ctx.keywords.get(s, 0) for s in accepts if s.isalpha() and s.islower()})
    exact, by_state = ctx.mistakes()
    key = (failure.state, failure.accepts)
    mistake: Mistake | None = exact.get(key + (tok.type,)) or by_state.get(key)
    if mistake is not None and misspelt is None:
        return Diagnostic.error(mistake.code, mistake.message, Label(span, found), help=mistake.help,
                                notes=notes)

    what = _describe_expected(accepts, _name_role(ctx, before))
    after = _context_words(ctx, before)
    in_point = bool(before) and before[-1].type == "NUMBER" and accepts <= {",", ")"}
    code = "E0005" if ("NUMBER" in accepts or in_point) else "E0002"
    help = f"the form is {quote_form(best_form)}" if best_form else _starts_help(ctx)
    if misspelt:
        help = f"did you mean `{misspelt}`?" + (f" (the form is {quote_form(best_form)})" if best_form else "")
    return Diagnostic.error(code, f"expected {what} after `{after}`", Label(span, found), help=help,
                            notes=notes)


def quote_form(form: str) -> str:
    """A form in double quotes, or in backticks when it contains double quotes itself."""
    return f"`{form}`" if '"' in form else f'"{form}"'


def _bad_character(source: Source, pos: int, ch: str) -> Diagnostic:
    shown = ch if ch.isprintable() and not ch.isspace() else f"U+{ord(ch):04X}"
    if ch.isalpha() or ch.isdigit():
        help = "names use the letters A-Z and a-z, digits and `_` (and do not start with a digit)"
    elif ch in "'`\u2018\u2019\u201c\u201d":
        help = 'strings are written in plain double quotes: "house.rmap"'
    elif ch.isspace():
        help = "replace it with a plain space"
    else:
        help = "remove it; comments start with `#`"
    return Diagnostic.error("E0003", f"unexpected character `{shown}`",
                            Label(source.span(pos, pos + 1), "not part of any word or symbol of RML"), help=help)


def _is_unknown_sentence(ctx: ErrorContext, before: Sequence[Token]) -> bool:
    if not before:
        return True
    if ctx.kind != "mission":
        return False
    words = [str(t) for t in before]
    return (len(before) == 1 and before[0].type == "NAME") or words in (["each", "robot"], ["every", "robot"])


def _unknown_sentence(ctx: ErrorContext, span, tok: Token, before, best_form: str | None) -> Diagnostic:
    what = "sentence" if ctx.kind == "mission" else "map statement"
    if not before:
        label = "the statement ends here" if tok.type == "$END" else f"no {what} starts with `{tok}`"
    elif tok.type == "$END":
        label = "expected a verb after the robot, such as " + ", ".join(f"`{v}`" for v in _VERBS)
    else:
        label = f"`{tok}` does not follow a robot in any sentence"
    help = f"did you mean {quote_form(best_form)}?" if best_form else _starts_help(ctx)
    first = str(before[0]) if before else str(tok)
    if ctx.kind == "mission" and first in _MAP_WORDS:
        help = f"`{first}` statements belong in the map file (`.rmap`) that `use map` names"
    elif ctx.kind == "map" and first in _MISSION_WORDS:
        help = f"`{first}` statements belong in a mission file (`.rml`); a map only describes the workspace"
    return Diagnostic.error("E0001", f"unknown {what}", Label(span, label), help=help)


def _starts_help(ctx: ErrorContext) -> str:
    if ctx.kind == "mission":
        return ("sentences start with a robot, `each robot`, `if`, `always`, `never`, `infinitely often`, "
                "`assume` or `ltl`; declarations with `mission`, `use map`, `robot`, `robots`, `sensor`, "
                "`action`, `group`, `model` or `dynamic obstacles`")
    return ("map statements start with `map`, `dimension`, `boundary`, `region`, `obstacle`, `connect` "
            "or `disconnect`")


def _describe_token(ctx: ErrorContext, tok: Token) -> str:
    if tok.type == "NAME":
        return f"`{tok}`" if str(tok) in ctx.keywords and len(tok) > 2 else f"name `{tok}`"
    if tok.type == "NUMBER":
        return f"number `{tok}`"
    if tok.type == "STRING":
        return f"string {tok}"
    return f"`{tok}`"


def _name_role(ctx: ErrorContext, before: Sequence[Token]) -> str:
    """What a name expected next would be, from the keyword before it or before its list."""
    i = len(before) - 1
    while i >= 0 and (before[i].type == "NAME" or str(before[i]) in (",", "and")):
        i -= 1
    return NAME_ROLES.get(str(before[i]), "a name") if i >= 0 else "a name"


def _describe_expected(accepts: set[str], role: str) -> str:
    parts: list[str] = []
    rest = set(accepts)
    if _CONDITION_START <= rest:
        parts.append("a condition")
        rest -= _CONDITION_START
    elif _FORMULA_START <= rest:
        parts.append("a formula")
        rest -= _FORMULA_START
    if _SHAPES <= rest:
        parts.append("a shape (`box`, `polygon`, `polyhedron` or `mesh`)")
        rest -= _SHAPES
    if _CONDITION_VERBS <= rest:
        parts.append("a verb (`is in`, `senses`, `has done`, ...)")
        rest -= _CONDITION_VERBS
    if _LTL_OPERATORS <= rest:
        parts.append("an operator (`&`, `|`, `->`, `<->`)")
        rest -= _LTL_OPERATORS
    if "NAME" in rest:
        parts.append(role)
    if "NUMBER" in rest:
        parts.append("a number")
    if "STRING" in rest:
        parts.append('a quoted file name such as "house.rmap"')
    parts.extend(f"`{_PHRASES.get(s, s)}`" for s in sorted(rest - {"NAME", "NUMBER", "STRING", "$END"}))
    if "$END" in rest:
        parts.append("the end of the statement")
    if not parts:
        return "nothing more"
    if len(parts) > 6:
        parts = parts[:5] + ["..."]
    return parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " or " + parts[-1]


def _context_words(ctx: ErrorContext, before: Sequence[Token]) -> str:
    """The last word before the error, with the keyword before it when both are keywords."""
    last = before[-1]
    words = [str(last)]
    if len(before) >= 2 and _is_keyword(ctx, last) and _is_keyword(ctx, before[-2]):
        words.insert(0, str(before[-2]))
    return " ".join(words)


def _is_keyword(ctx: ErrorContext, tok: Token) -> bool:
    return tok.type not in ("NAME", "NUMBER", "STRING") and str(tok).isalpha()


# ------------------------------------------------------------------------------ closest form

_WORD = re.compile(r'"[^"]*"?|\([^()]*\)?|[A-Za-z_][A-Za-z0-9_]*|[-+]?[0-9][0-9.eE+-]*|\S')
_HOLE = "\u00b7"


def _words(text: str) -> list[str]:
    return _WORD.findall(text)


def _shape_of(words: list[str], keywords: set[str], is_form: bool) -> list[str]:
    """The keywords of a line or form (misspelt ones corrected), after a hole for a leading subject."""
    out: list[str] = []
    for i, w in enumerate(words):
        if not (w[0].isalpha() or w[0] == "_"):
            continue
        if is_form:
            item = w if w.islower() else None
        elif w in keywords:
            item = w
        else:
            item = _correct(w, keywords)
        if item is not None:
            out.append(item)
        elif i == 0:
            out.append(_HOLE)
    return out


def _correct(word: str, keywords: dict[str, int]) -> str | None:
    """The keyword `word` is probably a misspelling of (`patrol`, `go`, `sense`), if any.

    `keywords` maps each candidate to a rank that breaks ties (`senses` before `sensed`)."""
    def rank(k: str) -> tuple:
        return (-difflib.SequenceMatcher(None, word, k).ratio(), keywords[k], k)
    prefixed = sorted((k for k in keywords if len(word) >= 2 and k.startswith(word) and k != word), key=rank)
    if prefixed:
        return prefixed[0]
    close = sorted((k for k in keywords if difflib.SequenceMatcher(None, word, k).ratio() >= 0.75), key=rank)
    return close[0] if close else None


def closest_form(ctx: ErrorContext, text: str) -> str | None:
    """The form of `ctx.forms` whose keywords best match the line, or None when none shares one."""
    words = _words(text)
    if words[:2] in (["each", "robot"], ["every", "robot"]):
        words = ["R"] + words[2:]
    line = _shape_of(words, ctx.form_keywords, is_form=False)
    best, best_score = None, 0.0
    for form, shape in ctx.form_shapes:
        matcher = difflib.SequenceMatcher(None, line, shape, autojunk=False)
        shared = sum(line[b.a + k] != _HOLE for b in matcher.get_matching_blocks() for k in range(b.size))
        score = matcher.ratio() if shared else 0.0
        if score > best_score + 1e-9:
            best, best_score = form, score
    return best if best_score >= 0.4 else None
