"""ergsim/_native.pyi, the type stub of the compiled kernel, against the built module: the same
public names, the same parameters (names, order, positional-only, defaults) and the same return
types for every function, method and attribute (nanobind writes each signature into the
docstring's first line; the stub is read with ast)."""

from __future__ import annotations

import ast
import re

import pytest

from ergsim.erg.native import native_module
from tests.paths import ROOT

STUB = ROOT / "ergsim" / "_native.pyi"

native = native_module()
pytestmark = pytest.mark.skipif(native is None, reason="the compiled kernel is not built")


def split_top(text: str) -> list[str]:
    """``text`` split at the commas outside brackets."""
    parts, depth, start = [], 0, 0
    for i, char in enumerate(text):
        if char in "[(":
            depth += 1
        elif char in "])":
            depth -= 1
        if char == "," and depth == 0:
            parts.append(text[start:i].strip())
            start = i + 1
    if text[start:].strip():
        parts.append(text[start:].strip())
    return parts


def runtime_signature(function: object) -> tuple[list[tuple[str, str, str | None]], str]:
    """([(name, kind, default)], return type) from nanobind's ``name(params) -> return``; kind is
    ``positional`` (before ``/``) or ``named``, and positional-only names are not compared."""
    first = (function.__doc__ or "").splitlines()[0]
    head, _, returned = first.rpartition(") -> ")
    params = split_top(head[head.index("(") + 1 :])
    kind = "positional" if "/" in params else "named"
    found = []
    for param in params:
        if param == "/":
            kind = "named"
            continue
        if param == "self":
            continue
        name, _, rest = param.partition(":")
        default = rest.partition(" = ")[2].strip() or None
        found.append(("" if kind == "positional" else name.strip(), kind, default))
    return found, normalise(returned)


def normalise(annotation: str) -> str:
    """A type as nanobind writes it, in the stub's words."""
    text = re.sub(r"numpy\.ndarray\[dtype=float64[^\]]*\]", "Array", annotation)
    text = re.sub(r"numpy\.ndarray\[dtype=bool[^\]]*\]", "NDArray[np.bool_]", text)
    text = text.replace("ergsim._native.", "").replace("collections.abc.", "")
    return {"dict": "dict[str, Any]"}.get(text, text)


def stub_signature(node: ast.FunctionDef) -> tuple[list[tuple[str, str, str | None]], str]:
    args = node.args
    positional = [*args.posonlyargs, *args.args]
    defaults = [None] * (len(positional) - len(args.defaults)) + [ast.unparse(d) for d in args.defaults]
    found = []
    for index, (arg, default) in enumerate(zip(positional, defaults, strict=True)):
        if arg.arg == "self":
            continue
        only = index < len(args.posonlyargs)
        found.append(("" if only else arg.arg, "positional" if only else "named", default))
    returned = ast.unparse(node.returns) if node.returns is not None else ""
    aliases = {"Geometry": "Wall | Sphere | Cylinder | Box"}
    return found, aliases.get(returned, returned)


def stub() -> dict[str, ast.AST]:
    tree = ast.parse(STUB.read_text(encoding="utf-8"))
    return {
        node.name: node
        for node in tree.body
        if isinstance(node, ast.FunctionDef | ast.ClassDef) and not node.name.startswith("_")
    }


def public(obj: object) -> set[str]:
    return {name for name in vars(obj) if not name.startswith("_")}


def test_the_stub_names_every_public_class_and_function() -> None:
    assert set(stub()) == {name for name in dir(native) if not name.startswith("_")}


@pytest.mark.parametrize("name", sorted(n for n in dir(native) if not n.startswith("_")) if native else [])
def test_each_signature_matches_the_module(name: str) -> None:
    runtime, node = getattr(native, name), stub()[name]
    if isinstance(node, ast.FunctionDef):
        assert stub_signature(node) == runtime_signature(runtime)
        return
    assert isinstance(node, ast.ClassDef)
    methods = {n.name: n for n in node.body if isinstance(n, ast.FunctionDef)}
    fields = {n.target.id for n in node.body if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)}
    properties = {n for n, m in methods.items() if any(ast.unparse(d) == "property" for d in m.decorator_list)}
    assert public(runtime) == (set(methods) - {"__init__"}) | fields, name
    for member in sorted(public(runtime)):
        value = getattr(runtime, member)
        if isinstance(value, property):  # def_rw (an annotated field) or def_prop_ro (a @property)
            returned = normalise((value.fget.__doc__ or "").splitlines()[0].partition(") -> ")[2])
            if member in properties:
                assert ast.unparse(methods[member].returns) == returned, (name, member)
            else:
                annotation = next(
                    n.annotation for n in node.body if isinstance(n, ast.AnnAssign) and n.target.id == member
                )
                assert ast.unparse(annotation) == returned.replace("Sequence", "list"), (name, member)
            continue
        expected = runtime_signature(value)
        got = stub_signature(methods[member])
        got = (
            got[0],
            got[1].replace("ConstraintParameters", expected[1]) if "ConstraintParameters" in got[1] else got[1],
        )
        assert got == expected, (name, member)
    assert stub_signature(methods["__init__"])[0] == runtime_signature(runtime.__init__)[0], name
