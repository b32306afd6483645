"""The keys of ergsim's YAML files as plain pydantic v2 types, and the messages of their errors.

A section is a frozen pydantic dataclass deriving from :class:`Spec` (decorated with
:data:`spec`): unknown keys forbidden, each key a field with a strict type from here and
:func:`key` (its description, unit first, and default); a rule across its keys is
:meth:`Spec.rules`. :func:`problems` turns a :class:`pydantic.ValidationError` into (key path,
message) pairs as users read them. Only ergsim's message helpers are imported, so that the
obstacle kinds can declare their scenario entries with it.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import itertools
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Annotated, Any, Literal, get_args

import numpy as np
import pydantic
from pydantic import AfterValidator, BeforeValidator, Field, PlainSerializer, Strict, TypeAdapter, ValidationError
from pydantic_core import InitErrorDetails, PydanticCustomError

from ergsim.errors import excerpt, listing

KeyPath = tuple[str | int, ...]
"""A path into a document: mapping keys (str) and list indices (int)."""

spec = pydantic.dataclasses.dataclass(frozen=True, eq=False, config=pydantic.ConfigDict(extra="forbid"))
"""The decorator of a section: a frozen pydantic dataclass, unknown keys forbidden."""


def show(value: object) -> str:
    """A value as a message quotes it: null and booleans as YAML, lists and mappings by their kind."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return f"a list of {plural(len(value), 'item')}"
    if isinstance(value, float):
        return f"{value:g}"
    return excerpt(value)


def plural(count: int, noun: str) -> str:
    """``"1 item"``, ``"3 items"``."""
    return f"{count} {noun}" if count == 1 else f"{count} {noun}s"


def fmt(number: float) -> str:
    """A number as a message writes it: ``1000``, ``0.01``, ``-0.1``."""
    return f"{number:g}"


def suggest(word: str, candidates: Sequence[str]) -> str:
    """``"; did you mean 'kappa'?"`` from close matches (difflib), else the list of candidates."""
    close = difflib.get_close_matches(word, list(candidates), n=3, cutoff=0.6)
    if close:
        quoted = [repr(c) for c in close]
        options = quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]
        return f"; did you mean {options}?"
    return "; expected one of: " + listing(candidates, quote=False) if candidates else ""


def increasing(items: Sequence[Any], key: str, what: str) -> Iterator[tuple[KeyPath, str]]:
    """A rule: the times ``t`` of the ``items`` of ``key`` increase strictly (``what`` names them)."""
    for i, (before, item) in enumerate(itertools.pairwise(items), 1):
        if not item.t > before.t:
            yield (key, i, "t"), f"{what} must increase strictly: {fmt(item.t)} follows {fmt(before.t)}"


def walk(value: Any, path: KeyPath = ()) -> Iterator[tuple[KeyPath, Any]]:
    """(key path, value) of ``value`` (at ``path``) and of everything in its mappings and lists."""
    stack = [(path, value)]
    while stack:
        here, item = stack.pop()
        yield here, item
        if isinstance(item, dict):
            stack.extend(((*here, k), v) for k, v in item.items())
        elif isinstance(item, list):
            stack.extend(((*here, i), v) for i, v in enumerate(item))


def frozen_array(values: Sequence[float] | np.ndarray) -> np.ndarray:
    """A read-only float array (the scenario objects are immutable)."""
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


def fail(message: str) -> Any:
    """Reject a value with ``message`` (as the user reads it), from a validator."""
    raise PydanticCustomError("scenario", message)  # no context: the message is not a template


@dataclasses.dataclass(frozen=True)
class Note:
    """Metadata of a type for its messages and the reference: why its upper bound or pattern is what
    it is, the lengths a vector may have (a 7-vector's messages name the joint)."""

    why: str = ""
    lengths: tuple[int, ...] = ()


def Number(*, gt: float | None = None, ge: float | None = None, lt: float | None = None, why: str = "") -> Any:
    """A finite number (an integer is one, a boolean is not) within the bounds (``why`` says why)."""
    return Annotated[float, Strict(), Field(gt=gt, ge=ge, lt=lt, allow_inf_nan=False), Note(why)]


Real = Number()
Positive = Number(gt=0)
NonNegative = Number(ge=0)


def Integer(*, ge: int | None = None, le: int | None = None, why: str = "") -> Any:
    """A whole number (not a float or a boolean) within the bounds (``why`` says why)."""
    return Annotated[int, Strict(), Field(ge=ge, le=le), Note(why)]


Flag = Annotated[bool, Strict()]


def Text(*, choices: Sequence[str] = (), pattern: str | None = None, why: str = "") -> Any:
    """A string, one of ``choices`` or matching ``pattern`` as a whole (``why`` says why)."""
    if choices:
        return Literal[tuple(choices)]
    return Annotated[str, Strict(), Field(pattern=None if pattern is None else f"^(?:{pattern})$"), Note(why)]


def Vector(length: int | tuple[int, ...], *, gt: float | None = None, ge: float | None = None) -> Any:
    """A list of finite numbers of a length (or one of several) as a read-only array, entries bounded."""
    lengths = (length,) if isinstance(length, int) else tuple(length)
    wrong = f"expected {' or '.join(map(str, lengths))} values, got {{}}"
    return Annotated[
        list[Number(gt=gt, ge=ge)],
        BeforeValidator(lambda value: value.tolist() if isinstance(value, np.ndarray) else value),
        AfterValidator(
            lambda values: frozen_array(values) if len(values) in lengths else fail(wrong.format(len(values)))
        ),
        PlainSerializer(lambda array: np.asarray(array).tolist()),
        Note(lengths=lengths),
    ]


Vec3 = Vector(3)
"""Three numbers: a point or a direction (m), or roll, pitch and yaw."""


def Items(item: type) -> Any:
    """A list of mappings, each a section ``item``; a tuple of them."""
    return Annotated[tuple[item, ...], BeforeValidator(lambda v: v if isinstance(v, list | tuple) else fail(_list(v)))]


def _list(value: object) -> str:
    return f"expected a list, got {show(value)}"


def Names(minimum: int = 1, what: str = "names") -> Any:
    """A list of at least ``minimum`` strings, as a tuple (a single string is not one)."""

    def check(value: object) -> tuple[str, ...]:
        if not isinstance(value, list | tuple) or len(value) < minimum or not all(isinstance(v, str) for v in value):
            fail(f"expected a list of {f'at least {minimum} ' if minimum else ''}{what}, got {show(value)}")
        return tuple(value)

    return Annotated[tuple[str, ...], pydantic.PlainValidator(check), PlainSerializer(list)]


MISSING: Any = object()
"""A required key not given: :func:`key`'s default for one, and what a before validator puts in the
place of a demanded key (:func:`optional`); its error says the key is missing."""


def key(description: str, default: Any = MISSING, *, hint: str = "", **kw: Any) -> Any:
    """A key: its ``description`` (unit first: "m, static margin δ"), ``default`` (absent: required,
    its "missing" message ending with ``hint``; None: optional) and more of pydantic's ``Field``."""
    if default is MISSING:
        return Field(description=description, json_schema_extra={"hint": hint} if hint else None, **kw)
    return Field(default, description=description, validate_default=default is not None, **kw)


def optional(description: str, *, hint: str = "", **kw: Any) -> Any:
    """A key required only when its section is on (its before validator puts :data:`MISSING` there)."""
    return Field(None, description=description, json_schema_extra={"hint": hint, "demanded": True}, **kw)


def equal(a: object, b: object) -> bool:
    """``a == b``, with numpy arrays (also inside tuples) compared by shape and value."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape and np.array_equal(a, b)
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(equal(x, y) for x, y in zip(a, b, strict=True))
    return a == b


class Spec:
    """The base of every section (decorate with :data:`spec`): equality by value, rules, plain form."""

    __hash__ = None  # type: ignore[assignment]

    def __eq__(self, other: object) -> bool:
        if other.__class__ is not self.__class__:
            return NotImplemented
        return all(equal(getattr(self, f.name), getattr(other, f.name)) for f in dataclasses.fields(self))  # type: ignore[arg-type]

    def rules(self) -> Iterator[tuple[KeyPath, str]]:
        """What is wrong across the (valid) keys of this section, at key paths below it."""
        return iter(())

    @pydantic.model_validator(mode="after")
    def _rules(self) -> Any:
        found = list(self.rules())
        return self if not found else reject([(path, message, 2) for path, message in found])

    def plain(self, data: dict[str, Any]) -> dict[str, Any]:
        """This section in the resolved document: absent keys that do not accept null left out."""
        fields = type(self).__pydantic_fields__
        nulls = {n for n, f in fields.items() if type(None) in get_args(f.annotation) and not _extra(f).get("demanded")}
        return {n: v for n, v in data.items() if v is not None or n in nulls}

    @pydantic.model_serializer(mode="wrap")
    def _plain(self, handler: Callable[[Any], dict[str, Any]]) -> dict[str, Any] | None:
        return None if self is None else self.plain(handler(self))  # None: an absent optional section


def dump(value: Spec) -> dict[str, Any]:
    """A section as plain data: mappings, lists, strings, numbers, booleans, None."""
    return TypeAdapter(type(value)).dump_python(value, mode="json")


class NotTaken:
    """Stands in for a key its place does not take (an ERG term's): its error names those it takes."""

    def __init__(self, names: Sequence[str]) -> None:
        self.names = list(names)


def _extra(info: Any) -> dict[str, Any]:
    extra = getattr(info, "json_schema_extra", None)  # info: a field, or None
    return extra if isinstance(extra, dict) else {}


def reject(problems: list[tuple[KeyPath, str, int]]) -> Any:
    """Raise ``problems`` (key paths below the value being validated) from a validator, as rules."""
    details = [InitErrorDetails(type=PydanticCustomError("rule", m), loc=p, input=None) for p, m, _ in problems]
    raise ValidationError.from_exception_data("rules", details)


def validate(annotation: Any, data: Any) -> tuple[Any, list[tuple[KeyPath, str, int]]]:
    """(``data`` validated as ``annotation`` or None, its problems as (key path, message, rank)).
    The rank orders them: unknown keys (0, outer first), bad values (1), rules across keys (2)."""
    try:
        return _adapter(annotation).validate_python(data), []
    except ValidationError as error:
        return None, problems(annotation, error)


@functools.cache
def _adapter(annotation: Any) -> TypeAdapter:
    """pydantic's validator of ``annotation``, built once."""
    return TypeAdapter(annotation)


def problems(root: Any, error: ValidationError) -> list[tuple[KeyPath, str, int]]:
    """Pydantic's errors of validating ``root`` as (key path, message as the user reads it, rank)."""
    found = [(tuple(e["loc"]), message(root, e), _rank(e)) for e in error.errors(include_url=False)]
    return sorted(found, key=lambda problem: (problem[2], len(problem[0]) if problem[2] == 0 else 0))


def _rank(error: Any) -> int:
    if error["type"] in ("unexpected_keyword_argument", "extra_forbidden") or isinstance(error.get("input"), NotTaken):
        return 0
    return 2 if error["type"] == "rule" else 1


def message(root: Any, error: Any) -> str:
    """One of pydantic's errors, as the user reads it."""
    kind, loc, value, ctx = error["type"], tuple(error["loc"]), error.get("input"), error.get("ctx") or {}
    owner, info, index = field_at(root, loc)
    meta = _metadata(root if info is None else info)
    length = next((m.lengths for m in meta if isinstance(m, Note) and m.lengths), ())
    if value is MISSING or kind == "missing":
        return f"required key is missing{_extra(info).get('hint', '')}"
    if isinstance(value, NotTaken) or kind in ("unexpected_keyword_argument", "extra_forbidden"):
        names = value.names if isinstance(value, NotTaken) else list(getattr(owner, "__pydantic_fields__", {}))
        return f"unknown key {excerpt(loc[-1])}{suggest(str(loc[-1]), names)}"
    if kind in ("dataclass_type", "dataclass_exact_type", "dict_type", "model_type"):
        return f"expected a mapping, got {show(value)}"
    if kind in ("list_type", "tuple_type"):
        expected = " or ".join(map(str, length))
        return f"expected a list of {expected} numbers, got {show(value)}" if length else _list(value)
    template = _TEXTS.get(kind)
    if kind == "float_type" and isinstance(value, int) and not isinstance(value, bool):
        template = "number too large, got {got}"
    if template is None:
        text = error["msg"]
    else:
        bound = {k: fmt(v) if isinstance(v, float) else v for k, v in ctx.items()}
        bound["pattern"] = str(ctx.get("pattern", "")).removeprefix("^(?:").removesuffix(")$")
        why = next((m.why for m in meta if isinstance(m, Note) and m.why), "")
        choices = str(ctx.get("expected", "")).replace(", ", " or ")
        text = template.format(**bound, why=why, got=show(value), choices=choices)
    if length == (7,) and index is not None and kind != "rule":
        text += f" (joint {index + 1})"
    return text


_TEXTS = {
    "float_type": "expected a number, got {got}",
    "finite_number": "must be finite, got {got}",
    "greater_than": "must be > {gt}, got {got}",
    "greater_than_equal": "must be >= {ge}, got {got}",
    "less_than": "must be < {lt}{why}, got {got}",
    "less_than_equal": "must be <= {le}{why}, got {got}",
    "int_type": "expected an integer, got {got}",
    "bool_type": "expected true or false, got {got}",
    "string_type": "expected a string, got {got}",
    "literal_error": "must be {choices}, got {got}",
    "string_pattern_mismatch": "must match {pattern}{why}, got {got}",
}


def _metadata(where: Any) -> list[Any]:
    """The metadata of a field (or an annotation), also that of the types it is made of."""
    found = list(getattr(where, "metadata", ()) or ())
    stack = [getattr(where, "annotation", where)]
    while stack:
        item = stack.pop()
        for meta in getattr(item, "__metadata__", ()):
            found.extend([meta, *getattr(meta, "metadata", ())])  # a Field() in Annotated: its constraints
        if section_of(item) is None:
            stack.extend(arg for arg in get_args(item) if arg is not Ellipsis and not isinstance(arg, str | int))
    return found


def field_at(root: Any, loc: KeyPath) -> tuple[Any, Any, int | None]:
    """(section, field, list index after it) at ``loc`` below ``root``; no field for an unknown key."""
    cls, info, index = section_of(root), None, None
    for part in loc:
        if isinstance(part, int):
            index = part
            continue
        fields = getattr(cls, "__pydantic_fields__", None) or {}
        if part not in fields:
            return cls, None, None
        info, index = fields[part], None
        cls = section_of(info.annotation) or cls
    return cls, info, index


def section_of(annotation: Any) -> Any:
    """The section class an annotation holds (through Annotated, Optional and tuples), or None."""
    stack = [annotation]
    while stack:
        item = stack.pop()
        if getattr(item, "__pydantic_fields__", None) is not None and isinstance(item, type):
            return item
        stack.extend(arg for arg in get_args(item) if arg is not Ellipsis)
    return None


#: What a unit is made of: "Nm s/rad", "kg m²", "1/s²" are units, "free text" is not.
UNIT_ATOMS = ("s", "m", "Hz", "rad", "J", "Nm", "kg", "deg", "1")
_ATOM = re.compile(r"([A-Za-z1]+)[²³]?")


def key_unit(root: type, path: KeyPath) -> str:
    """The unit of a key (``"m"``): its description before the first comma, if a unit; else ""."""
    _, info, _ = field_at(root, path)
    head = (info.description or "" if info is not None else "").split(",", 1)[0].strip()
    atoms = [_ATOM.fullmatch(atom) for word in head.split() for atom in word.split("/")]
    return head if atoms and all(a is not None and a.group(1) in UNIT_ATOMS for a in atoms) else ""
