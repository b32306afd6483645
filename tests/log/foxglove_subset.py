"""The subset of JSON Schema that Foxglove turns into message datatypes, restated in Python.

Foxglove derives a channel's datatypes (the fields its panels plot and browse) from the JSON
Schema with the algorithm of ``parseJsonSchema`` in foxglove/mcap's
``typescript/support/src/parseJsonSchema.ts`` (``@foxglove/mcap-support``), which throws on
anything outside this subset. :func:`foxglove_parse_problems` lists, instead of throwing, every
place of a schema that the algorithm would reject (an empty list: the schema parses):

- an object schema (the root, and every nested object, also as array items) has
  ``"type": "object"`` (one string, not a list) and a ``properties`` object; only ``properties``
  is read (``additionalProperties``, ``required`` and the rest are ignored);
- a property with a ``oneOf`` list is an enum: every alternative must have a numeric ``const``
  (a JSON number: not a string, not a boolean); ergsim also wants a ``title`` for each, which
  becomes the constant's name;
- any other property has exactly one ``type``: ``boolean``; ``string`` with no
  ``contentEncoding`` or ``"base64"``; ``number`` or ``integer``; ``object`` (as above); or
  ``array`` with an ``items`` schema of one type among boolean, string (no
  ``contentEncoding``), number, integer and object. A type list (``["number", "null"]``),
  ``"null"``, a missing type, arrays of arrays and enum items are rejected.

This is our own statement of those rules, for the tests; it does not copy Foxglove's code.
"""

from __future__ import annotations

from typing import Any

SCALARS = frozenset(("boolean", "string", "number", "integer"))


def _is_number(value: Any) -> bool:
    """A JSON number (JavaScript typeof "number"): int or float, and not a bool."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def foxglove_parse_problems(schema: Any, path: str = "root") -> list[str]:
    """Where ``schema`` (an object schema) leaves Foxglove's parseable subset; [] if nowhere."""
    if not isinstance(schema, dict):
        return [f"{path}: not a schema object"]
    if schema.get("type") != "object":
        return [f"{path}: type {schema.get('type')!r}, expected 'object'"]
    properties = schema.get("properties")
    if not isinstance(properties, dict):
        return [f"{path}: an object without properties"]
    problems: list[str] = []
    for name, field in properties.items():
        problems += _field_problems(field, f"{path}.{name}")
    return problems


def _field_problems(field: Any, where: str) -> list[str]:
    if not isinstance(field, dict):
        return [f"{where}: not a schema object"]
    if isinstance(field.get("oneOf"), list):
        alternatives = field["oneOf"]
        if not all(isinstance(a, dict) and _is_number(a.get("const")) for a in alternatives):
            return [f"{where}: oneOf alternatives must all be numeric constants"]
        if not all(isinstance(a.get("title"), str) and a["title"] for a in alternatives):
            return [f"{where}: oneOf constants need a title (the constant's name)"]
        return []
    kind = field.get("type")
    if not isinstance(kind, str):
        return [f"{where}: type {kind!r}: one type per field, no type lists"]
    if kind in ("boolean", "number", "integer"):
        return []
    if kind == "string":
        if field.get("contentEncoding", "base64") != "base64":
            return [f"{where}: unsupported contentEncoding {field['contentEncoding']!r}"]
        return []
    if kind == "object":
        return foxglove_parse_problems(field, where)
    if kind == "array":
        items = field.get("items")
        if not isinstance(items, dict):
            return [f"{where}: an array needs one items schema, got {items!r}"]
        item_kind = items.get("type")
        if item_kind == "object":
            return foxglove_parse_problems(items, f"{where}[]")
        if not isinstance(item_kind, str) or item_kind not in SCALARS:
            return [f"{where}[]: unsupported item type {item_kind!r}"]
        if item_kind == "string" and "contentEncoding" in items:
            return [f"{where}[]: string items cannot have a contentEncoding"]
        return []
    return [f"{where}: unsupported type {kind!r}"]


def type_lists_or_nulls(value: Any, path: str = "root") -> list[str]:
    """Every ``type`` anywhere in ``value`` (also under additionalProperties, which the parser
    skips) that is a list or ``"null"``: ergsim's schemas have none."""
    found = []
    if isinstance(value, dict):
        kind = value.get("type")
        if isinstance(kind, list) or kind == "null":
            found.append(f"{path}: type {kind!r}")
        for key, sub in value.items():
            if key != "const":
                found += type_lists_or_nulls(sub, f"{path}/{key}")
    elif isinstance(value, list):
        for i, sub in enumerate(value):
            found += type_lists_or_nulls(sub, f"{path}/{i}")
    return found
