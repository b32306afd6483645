"""docs/scenario-reference.md: every key of a scenario file, generated from the models.

``python -m ergsim.scenario.reference`` writes it (``make docs``); ``--check`` exits 1 if it is
not current. Each row is one key: path, unit, type and bounds, default and description.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

from annotated_types import Ge, Gt, Le, Lt
from pydantic.fields import FieldInfo

from ergsim.keys import Note, _extra, _metadata, key_unit, section_of
from ergsim.scenario.schema import TERM_KEYS, Document, TermSpec

PATH = Path(__file__).resolve().parents[2] / "docs" / "scenario-reference.md"

HEADER = """\
# Scenario reference

Every key of a scenario file, generated from the models by `python -m ergsim.scenario.reference`
(`make docs`; a test keeps this file current). Units are SI, angles in rad unless a key says
`_deg`. "required" keys must be given (in the file or an include); "required when on" keys only
when their section is enabled (`erg.enabled`, a term's `enabled`). `[i]` is an item of a list.
`expect:` takes the summary metrics of [scenarios.md](scenarios.md#checks-and-summary-metrics).
How to write a scenario: [scenarios.md](scenarios.md).

| key | unit | value | default | what |
| --- | --- | --- | --- | --- |
"""


def render() -> str:
    """The reference, as Markdown."""
    rows: list[str] = []
    _rows(Document, (), rows)
    return HEADER + "\n".join(rows) + "\n"


def _rows(cls: type, path: tuple[str, ...], rows: list[str]) -> None:
    takes = TERM_KEYS.get(path[-1], ()) if cls is TermSpec and path else None
    for name, info in cls.__pydantic_fields__.items():
        if takes is not None and name not in ("enabled", *takes):
            continue  # a key this term does not take
        here = (*path, info.alias or name)
        inner, many = section_of(info.annotation), get_origin(info.annotation) is tuple  # Items(section)
        key = ".".join(here).replace(".[i]", "[i]")
        unit = key_unit(Document, tuple(p for p in here if p != "[i]")) if info.alias is None else ""
        description = (info.description or "").removeprefix(unit).lstrip(", ")
        rows.append(
            f"| `{key}` | {unit or '–'} | {_value(info, inner, many)} | {_default(info)} | {_cell(description)} |"
        )
        if inner is not None:
            _rows(inner, (*here, "[i]") if many else here, rows)


def _value(info: FieldInfo, inner: type | None, many: bool) -> str:
    """What a value must be: its type and bounds."""
    if inner is not None:
        return "list of mappings" if many else "mapping"
    meta = _metadata(info)
    signs = ((Gt, "gt", ">"), (Ge, "ge", "≥"), (Lt, "lt", "<"), (Le, "le", "≤"))
    bounds = [f"{sign} {getattr(item, name):g}" for item in meta for cls, name, sign in signs if isinstance(item, cls)]
    lengths = next((m.lengths for m in meta if isinstance(m, Note) and m.lengths), None)
    base = _kind(info.annotation)
    if lengths is not None:
        base = f"list of {' or '.join(map(str, lengths))} numbers"
        base = f"mapping of names to {base.replace('list', 'lists')}" if get_origin(info.annotation) is dict else base
    why = next((m.why.strip() for m in meta if isinstance(m, Note) and m.why), "")
    return _cell(" ".join([base, ", ".join(dict.fromkeys(bounds)), why]).strip())


def _kind(annotation: Any) -> str:
    if hasattr(annotation, "__metadata__"):
        return _kind(annotation.__origin__)
    args = [a for a in get_args(annotation) if a is not type(None)]
    if get_origin(annotation) is Literal:
        return "one of " + ", ".join(str(a) for a in get_args(annotation))
    for type_, kind in ((float, "number"), (int, "integer"), (bool, "true or false"), (str, "text")):
        if annotation is type_:
            return kind
    if len(args) == 1:
        return _kind(args[0]) + " or null"
    if get_origin(annotation) is dict:
        return "mapping"
    return "see what it is" if annotation is not tuple else "list"


def _default(info: FieldInfo) -> str:
    if _extra(info).get("demanded"):
        return "required when on"
    if info.is_required():
        return "required"
    if info.default is None:
        return "–"
    return "its keys' defaults" if info.default == {} else _cell(f"`{_yaml(info.default)}`")


def _yaml(value: Any) -> str:
    """A default as YAML writes it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_yaml(item) for item in value) + "]"
    return f"{value:g}" if isinstance(value, float) else str(value) or '""'


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def main(argv: list[str]) -> int:
    text = render()
    if "--check" in argv:
        current = PATH.read_text(encoding="utf-8") if PATH.exists() else ""
        if current != text:
            print(f"{PATH} is not current: run python -m ergsim.scenario.reference", file=sys.stderr)
            return 1
        return 0
    PATH.write_text(text, encoding="utf-8")
    print(f"wrote {PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
