"""The planner-spec grammar: how a planner or a reasoner and its options are written, on every command and in Python.

One grammar, one parser (:func:`parse_spec`, :func:`parse_specs`), one canonical text
(:func:`format_spec`)::

    specs  := spec ("," spec)*
    spec   := NAME [":" option ("," option)*]
    option := KEY "=" value
    value  := NAME "(" [option ("," option)*] ")"   a nested spec: a reasoner with its options
            | '"' text '"'                          any characters; \\" and \\\\ escaped
            | bare                                  any characters but , ( ) " ' (spaces around are dropped)

    astar
    rrtstar:iterations=2000,first_solution=true
    satplanner:memory=false,reasoner=llm(model=o1,llm_cache=o1.sqlite)

NAME and KEY are letters, digits, ``_``, ``-`` and ``.``; in a KEY ``-`` means ``_``. In a
list of specs a ``,`` followed by ``KEY=`` continues the current spec's options and anything
else starts the next spec, so ``astar,satplanner:memory=false,dijkstra`` is three specs.
On a shell put the whole spec in single quotes (the parentheses need them).

Options are typed by the class that owns them (:class:`Configurable`): a frozen dataclass
``Options`` whose fields declare each option's type, default and one-line help (the
field's docstring). An option whose value is itself a spec (SATPlanner's ``reasoner``) is a
field of type :class:`Spec` with ``metadata={"registry": KIND}``; its value is checked
against that registry's class in the same way. A renamed option keeps its former name in
``metadata["formerly"]``: the former spelling is refused with the new one, and the
configuration that results are keyed by (:func:`config_dict`) keeps the former name, so
results stored before the rename keep their key. An option added later that leaves the
planner's decisions as they were at its default has ``metadata["keyed_if_set"]``: it enters
that configuration only when set to something else, so results stored before it keep theirs. An option
that moved into a nested spec is named in that spec field's ``metadata["moved_in"]`` (option -> the spec it
moved to): the former spelling is refused with the new one.

A field's range is declared beside it in ``metadata``: ``min`` and ``max`` (inclusive), ``above`` (an exclusive
lower bound: ``above=0`` is "> 0") and ``choices``; an ``int`` field with a range also takes only integers. One
function checks it (:func:`check_ranges`), on every path an Options instance is made: where the option enters as
text or typed values (:func:`make_options`), and when Python constructs an Options class directly, if the class
derives from :class:`Checked` (its ``__post_init__``). ``satplanner planners`` lists the range beside the option.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import itertools
import os
import re
import textwrap
import typing
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, get_type_hints

from satplanner.errors import InputError, did_you_mean
from satplanner.registry import registry

_NAME = re.compile(r"[A-Za-z0-9_.\-]+")
_SPECIAL = set(",()\"'")
MAX_NESTING = 16
"""Deepest nesting of specs in values (``a(b=c(d=...))``) the parser follows; deeper text is refused.
The parser descends once per level, so a bound keeps hostile text from exhausting the stack."""


@dataclass(frozen=True)
class Spec:
    """A name with options: ``NAME[:KEY=VALUE,...]``; values are text, typed values or nested specs."""

    name: str
    options: tuple[tuple[str, Any], ...] = ()

    def __str__(self) -> str:
        return format_spec(self)

    def to_json(self) -> dict[str, Any]:
        """JSON-ready form (typed values kept, nested specs as objects); :meth:`from_json` reads it back."""
        return {"name": self.name, "options": [[k, _json_value(v)] for k, v in self.options]}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Spec:
        """The spec :meth:`to_json` wrote."""
        return cls(str(data["name"]), tuple((str(k), _from_json_value(v)) for k, v in data["options"]))


# --- text -> Spec ------------------------------------------------------------------------------


def parse_spec(text: str) -> Spec:
    """One spec from its text; anything but exactly one spec raises :class:`InputError`."""
    specs = parse_specs(text)
    if len(specs) != 1:
        raise InputError(f"expected one planner spec, got {len(specs)} in {text!r}")
    return specs[0]


def parse_specs(texts: str | Iterable[str]) -> list[Spec]:
    """Every spec of one text or of several (a repeated ``--planner``), in order."""
    if isinstance(texts, str):
        texts = [texts]
    return [spec for text in texts if text.strip() for spec in _Parser(text).specs()]


def parse_value_spec(text: str, what: str = "reasoner spec") -> Spec:
    """A spec written as an option value: ``NAME`` or ``NAME(KEY=VALUE,...)`` (e.g. ``llm(model=o1)``)."""
    parser = _Parser(text, what)
    value = parser.value()
    parser.end()
    if isinstance(value, Spec):
        return value
    if not _NAME.fullmatch(value):
        raise parser.fail("expected NAME or NAME(KEY=VALUE,...)")
    return Spec(value)


def parse_assignments(pairs: Iterable[str], what: str = "option") -> dict[str, Any]:
    """``KEY=VALUE`` strings (a repeatable CLI option) as a dict, read with the spec grammar's option rule."""
    out: dict[str, Any] = {}
    for pair in pairs:
        parser = _Parser(pair, what)
        key, value = parser.option()
        parser.end()
        out[key] = value
    return out


class _Parser:
    """Recursive descent over the grammar in the module docstring."""

    def __init__(self, text: str, what: str = "planner spec") -> None:
        self.text, self.pos, self.what = text, 0, what
        self.depth = 0

    def fail(self, message: str) -> InputError:
        return InputError(f"bad {self.what} {self.text!r}: {message} (at character {self.pos + 1})")

    def peek(self) -> str:
        while self.pos < len(self.text) and self.text[self.pos].isspace():
            self.pos += 1
        return self.text[self.pos : self.pos + 1]

    def end(self) -> None:
        if self.peek():
            raise self.fail(f"unexpected {self.peek()!r}")

    def name(self, expected: str) -> str:
        self.peek()
        match = _NAME.match(self.text, self.pos)
        if match is None:
            raise self.fail(f"expected {expected}")
        self.pos = match.end()
        return match.group()

    def specs(self) -> list[Spec]:
        out = [self.spec()]
        while self.peek() == ",":
            self.pos += 1
            out.append(self.spec())
        self.end()
        return out

    def spec(self) -> Spec:
        name = self.name("a name")
        options: list[tuple[str, Any]] = []
        if self.peek() == ":":
            self.pos += 1
            options.append(self.option())
            while self.peek() == "," and self._option_follows():
                self.pos += 1
                options.append(self.option())
        return Spec(name, _unique(options, self))

    def _option_follows(self) -> bool:
        """After a ``,``: is the next item ``KEY=...`` (an option) rather than a spec?"""
        rest = self.text[self.pos + 1 :].lstrip()
        match = _NAME.match(rest)
        return match is not None and rest[match.end() :].lstrip().startswith("=")

    def option(self) -> tuple[str, Any]:
        key = self.name("KEY=VALUE").replace("-", "_")
        if self.peek() != "=":
            raise self.fail(f"expected '=' after {key!r}")
        self.pos += 1
        return key, self.value()

    def value(self) -> Any:
        first = self.peek()
        if first in ('"', "'"):
            return self.quoted(first)
        match = _NAME.match(self.text, self.pos)
        if match is not None and self.text[match.end() : match.end() + 1] == "(":
            self.pos = match.end() + 1
            return self.nested(match.group())
        start = self.pos
        while self.pos < len(self.text) and self.text[self.pos] not in ",)":
            if self.text[self.pos] in _SPECIAL:
                raise self.fail('quote a value with ( or quotes in it: KEY="VALUE"')
            self.pos += 1
        return self.text[start : self.pos].strip()

    def nested(self, name: str) -> Spec:
        """The options of ``NAME(`` up to its ``)``, at most :data:`MAX_NESTING` specs deep."""
        if self.depth == MAX_NESTING:
            raise self.fail(f"specs nested more than {MAX_NESTING} deep")
        self.depth += 1
        options: list[tuple[str, Any]] = []
        if self.peek() != ")":
            options.append(self.option())
            while self.peek() == ",":
                self.pos += 1
                options.append(self.option())
        if self.peek() != ")":
            raise self.fail(f"expected ')' to close {name}(")
        self.pos += 1
        self.depth -= 1
        return Spec(name, _unique(options, self))

    def quoted(self, quote: str) -> str:
        self.pos += 1
        out = []
        while self.pos < len(self.text) and self.text[self.pos] != quote:
            if self.text[self.pos] == "\\" and self.pos + 1 < len(self.text):
                self.pos += 1
            out.append(self.text[self.pos])
            self.pos += 1
        if self.pos >= len(self.text):
            raise self.fail(f"unclosed {quote}")
        self.pos += 1
        return "".join(out)


def _unique(options: list[tuple[str, Any]], parser: _Parser) -> tuple[tuple[str, Any], ...]:
    keys = [k for k, _ in options]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        raise parser.fail(f"option {twice[0]!r} given twice")
    return tuple(options)


# --- Spec -> text ------------------------------------------------------------------------------


def format_spec(spec: Spec) -> str:
    """The spec's canonical text: ``parse_spec(format_spec(s)) == s`` for a spec of text values."""
    if not spec.options:
        return spec.name
    return spec.name + ":" + format_options(spec.options)


def format_value(value: Any) -> str:
    """One option value as it is written in a spec."""
    if isinstance(value, Spec):
        return value.name + (f"({format_options(value.options)})" if value.options else "")
    if isinstance(value, bool):
        return "true" if value else "false"
    text = str(value)
    if not text or text != text.strip() or _SPECIAL & set(text):
        return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return text


def format_options(options: tuple[tuple[str, Any], ...]) -> str:
    """``KEY=VALUE,...`` of a spec's options, canonical."""
    return ",".join(f"{k}={format_value(v)}" for k, v in options)


def _json_value(value: Any) -> Any:
    return {"spec": value.to_json()} if isinstance(value, Spec) else value


def _from_json_value(value: Any) -> Any:
    return Spec.from_json(value["spec"]) if isinstance(value, dict) and "spec" in value else value


# --- typed options -----------------------------------------------------------------------------


@dataclass(frozen=True)
class NoOptions:
    """Options of a planner or reasoner that has none."""


@dataclass(frozen=True)
class OptionDoc:
    """One option as ``satplanner planners`` lists it."""

    name: str
    type: str
    default: str
    help: str
    range: str = ""
    """The declared range (``>= 1``, ``between 0 and 5``, ``one of none, rule``); empty when there is none."""


class RangeError(InputError):
    """An option outside the range declared in its field's metadata (:func:`check_ranges`)."""


class Checked:
    """Base of an Options dataclass whose declared ranges are checked however it is made.

    ``__post_init__`` runs :func:`check_ranges`, the one check :func:`make_options` runs too, so
    ``AgentConfig(lidar_range=0)`` in Python is refused exactly as ``satplanner:lidar_range=0`` is.
    A subclass with a check that is not a range (a relation between two fields) extends
    ``__post_init__`` and calls ``super().__post_init__()`` first.
    """

    def __post_init__(self) -> None:
        check_ranges(self)


class Configurable:
    """A class built from a spec: a registered ``name`` with typed ``Options`` (a frozen dataclass).

    ``Thing(**options)`` checks every option against ``Options`` (unknown names, former
    spellings and ill-typed values raise :class:`InputError` naming the option) and keeps
    the typed, validated instance as ``self.options``.
    """

    name: ClassVar[str]
    kind: ClassVar[str] = "component"
    """What the registry calls it (``planner``, ``reasoner``), for messages."""
    Options: ClassVar[type] = NoOptions

    def __init__(self, **options: Any) -> None:
        self.options = make_options(self.Options, options, f"{self.kind} {self.name!r}")

    @classmethod
    def canonical_spec(cls, options: Mapping[str, Any] | None = None) -> Spec:
        """The canonical spec of this class with ``options`` (typed; only non-defaults kept, in field order)."""
        typed = make_options(cls.Options, options or {}, f"{cls.kind} {cls.name!r}")
        return Spec(cls.name, non_defaults(typed))

    @classmethod
    def option_docs(cls) -> list[OptionDoc]:
        """Every option with its type, default and one line of help."""
        return option_docs(cls.Options)


def make_options(options_cls: type, values: Mapping[str, Any], owner: str) -> Any:
    """An ``options_cls`` instance from text or typed values; problems raise :class:`InputError` naming the option."""
    fields = {f.name: f for f in dataclasses.fields(options_cls)}
    hints = get_type_hints(options_cls)
    former = {f.metadata["formerly"]: f.name for f in fields.values() if "formerly" in f.metadata}
    moved = {k: f"{f.name}={spec}" for f in fields.values() for k, spec in f.metadata.get("moved_in", {}).items()}
    typed: dict[str, Any] = {}
    for raw_key, value in values.items():
        key = raw_key.replace("-", "_")
        if key in former:
            raise InputError(
                f"{owner} option {key!r} is now called {former[key]!r}: write {former[key]}={format_value(value)}"
            )
        if key in moved:
            raise _moved_error(owner, key, moved, values)
        nested = key.removesuffix("_options")
        if key != nested and nested in fields and "registry" in fields[nested].metadata:
            raise InputError(f"{owner} has no option {key!r}: {_nested_hint(nested, values, fields[nested], value)}")
        if key not in fields:
            hint = did_you_mean(key, fields)
            raise InputError(f"{owner} has no option {key!r}{hint}; known: {', '.join(fields) or 'none'}")
        typed[key] = _typed_value(value, hints[key], fields[key], f"{owner} option {key!r}")
    try:
        options = options_cls(**typed)
        if not isinstance(options, Checked):
            check_ranges(options)
    except RangeError as exc:
        raise InputError(f"{owner} {exc.cause}") from None
    except InputError as exc:
        raise InputError(f"{owner}: {exc.cause}") from None
    return options


def _moved_error(owner: str, key: str, moved: Mapping[str, str], values: Mapping[str, Any]) -> InputError:
    """The error for an option that moved into a nested spec (``metadata["moved_in"]`` of the spec's field: option ->
    the spec it moved to), showing every such option given in its new place."""
    home = moved[key]
    inner = ",".join(f"{k}={format_value(v)}" for k, v in values.items() if moved.get(k.replace("-", "_")) == home)
    return InputError(f"{owner} option {key!r} is now an option of {home.split('=')[-1]}: write {home}({inner})")


def check_ranges(options: Any) -> None:
    """Every field's range declared beside it (``metadata`` ``min``, ``max``, ``above``, ``choices``; module
    docstring), as OMPL's ``ParamSet`` declares its parameters' ranges: raises :class:`RangeError` naming the option
    and the bad value. The one check of both paths, :func:`make_options` and :class:`Checked`."""
    for f in _ranged_fields(type(options)):
        value = getattr(options, f.name)
        if f.type in ("int", int) and (not isinstance(value, int) or isinstance(value, bool)):
            raise RangeError(f"option {f.name!r} expects int, got {value!r}")
        if not _in_range(value, f):
            raise RangeError(f"option {f.name!r} must be {range_text(f)}, got {format_value(value)}")


_RANGE_KEYS = frozenset({"min", "max", "above", "choices"})
_RANGED: dict[type, tuple[dataclasses.Field[Any], ...]] = {}


def _ranged_fields(options_cls: type) -> tuple[dataclasses.Field[Any], ...]:
    """The fields of ``options_cls`` with a declared range (looked up once per class)."""
    found = _RANGED.get(options_cls)
    if found is None:
        found = _RANGED[options_cls] = tuple(
            f for f in dataclasses.fields(options_cls) if _RANGE_KEYS & f.metadata.keys()
        )
    return found


def _in_range(value: Any, field: dataclasses.Field[Any]) -> bool:
    meta = field.metadata
    if "choices" in meta and value not in meta["choices"]:
        return False
    low, high, above = meta.get("min"), meta.get("max"), meta.get("above")
    try:  # written so that NaN is out of every range
        return (low is None or value >= low) and (high is None or value <= high) and (above is None or value > above)
    except TypeError:  # not a number (a Python caller's str)
        return False


def range_text(field: dataclasses.Field[Any]) -> str:
    """The range declared beside ``field`` in words (``>= 1``, ``between 0 and 5``, ``one of a, b``); ``""``: none."""
    meta = field.metadata
    if "choices" in meta:
        return "one of " + ", ".join(map(format_value, meta["choices"]))
    low, high, above = meta.get("min"), meta.get("max"), meta.get("above")
    if low is not None and high is not None and above is None:
        return f"between {low} and {high}"
    return " and ".join(
        f"{sign} {bound}" for sign, bound in ((">=", low), (">", above), ("<=", high)) if bound is not None
    )


def _nested_hint(key: str, values: Mapping[str, Any], field: dataclasses.Field[Any], options: Any) -> str:
    """How a former ``KEY_options=K=V;K=V`` is written now: ``KEY=NAME(K=V,K=V)``."""
    name = values.get(key, field.default)
    name = name.name if isinstance(name, Spec) else str(name)
    if isinstance(options, str):
        inner = options.replace(";", ",")
    else:
        inner = ",".join(f"{k}={format_value(v)}" for k, v in options)
    return f"the {key}'s options go in parentheses: write {key}={name}({inner})"


def non_defaults(options: Any) -> tuple[tuple[str, Any], ...]:
    """The ``(name, value)`` pairs of an Options instance that differ from the defaults, in field order."""
    defaults = type(options)()
    return tuple(
        (f.name, getattr(options, f.name))
        for f in dataclasses.fields(options)
        if getattr(options, f.name) != getattr(defaults, f.name)
    )


def config_dict(options: Any) -> dict[str, Any]:
    """Every option of an Options instance, JSON-ready: the configuration results are keyed by.

    A nested spec field ``F`` is written as ``F`` (the name) and ``F_options`` (``[key, text]``
    pairs of its non-default options); a renamed field under its former name; a ``keyed_if_set``
    field only when it differs from its default (module docstring).
    """
    out: dict[str, Any] = {}
    for f in dataclasses.fields(options):
        key, value = f.metadata.get("formerly", f.name), getattr(options, f.name)
        if f.metadata.get("keyed_if_set") and value == f.default:
            continue
        if isinstance(value, Spec):
            out[key] = value.name
            out[f"{key}_options"] = [[k, format_value(v)] for k, v in value.options]
        else:
            out[key] = value
    return out


def coerce(raw: str, kind: Any, key: str) -> Any:
    """Convert option text to the declared type: bool, int, float, str, or integers joined by ``-`` (a tuple)."""
    try:
        if kind is bool:
            if raw.lower() not in ("1", "0", "true", "false", "yes", "no"):
                raise ValueError(raw)
            return raw.lower() in ("1", "true", "yes")
        if kind in (int, float):
            return kind(raw)
        if typing.get_origin(kind) is tuple:
            parts = tuple(int(part) for part in raw.split("-"))
            if ... not in typing.get_args(kind) and len(parts) != len(typing.get_args(kind)):
                raise ValueError(raw)
            return parts
    except ValueError:
        raise InputError(f"{key} expects {_type_name(kind)}, got {raw!r}") from None
    return raw


def _typed_value(value: Any, kind: Any, field: dataclasses.Field[Any], what: str) -> Any:
    """``value`` (text, a typed value or a spec) as the field's declared type."""
    kind_name = field.metadata.get("registry")
    if kind_name is not None:
        spec = value if isinstance(value, Spec) else parse_value_spec(value) if isinstance(value, str) else None
        if spec is None:
            raise InputError(f"{what} expects a {kind_name} spec such as NAME(KEY=VALUE,...), got {value!r}")
        cls = registry(kind_name).get(spec.name)
        return cls.canonical_spec(dict(spec.options))
    if isinstance(value, Spec):
        raise InputError(f"{what} expects {_type_name(kind)}, not a nested spec {format_value(value)}")
    if isinstance(value, str):
        return coerce(value, kind, what)
    if kind is float and isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    if kind is str and isinstance(value, os.PathLike):
        return os.fspath(value)
    if typing.get_origin(kind) is tuple and isinstance(value, tuple | list):
        return tuple(value)
    plain = typing.get_origin(kind) or kind
    if (isinstance(plain, type) and not isinstance(value, plain)) or (plain is int and isinstance(value, bool)):
        raise InputError(f"{what} expects {_type_name(kind)}, got {value!r}")
    return value


def _type_name(kind: Any) -> str:
    if typing.get_origin(kind) is tuple:
        return "integers A-B-..." if ... in typing.get_args(kind) else "a range LOW-HIGH"
    if isinstance(kind, type) and issubclass(kind, Spec):
        return "a spec"
    return getattr(kind, "__name__", str(kind))


# --- documentation -----------------------------------------------------------------------------


def option_docs(options_cls: type) -> list[OptionDoc]:
    """Each field of ``options_cls``: name, type, default, help (``metadata["help"]`` or its docstring) and range."""
    hints = get_type_hints(options_cls)
    docs = field_docstrings(options_cls)
    defaults = options_cls()
    out = []
    for f in dataclasses.fields(options_cls):
        kind = f.metadata.get("registry") or _type_name(hints[f.name])
        text = f.metadata.get("help") or docs.get(f.name, "")
        out.append(OptionDoc(f.name, str(kind), format_value(getattr(defaults, f.name)), text, range_text(f)))
    return out


def field_docstrings(cls: type) -> dict[str, str]:
    """The first line of each field's docstring (a string right below the field), over the class's bases.

    Python keeps no attribute docstrings at run time, so they are read from the source with ``ast``.
    """
    out: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        except (OSError, TypeError, SyntaxError):
            continue
        body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
        for node, after in itertools.pairwise(body):
            if (
                isinstance(node, ast.AnnAssign)
                and isinstance(node.target, ast.Name)
                and isinstance(after, ast.Expr)
                and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)
            ):
                out[node.target.id] = inspect.cleandoc(after.value.value).split("\n\n")[0].replace("\n", " ")
    return out
