"""Count the imports inside functions (and methods) of the ergsim package.

Usage: python tools/function_imports.py [--list] [PACKAGE_DIR]

Prints the number of ``import``/``from ... import`` statements nested in a function body (any
depth), per top-level subpackage and in total; ``--list`` prints each one as file:line: module.
docs/architecture.md reports its numbers.
"""

from __future__ import annotations

import ast
import sys
from collections import Counter
from pathlib import Path


def function_imports(root: Path) -> list[tuple[Path, int, str]]:
    """(file, line, imported module) of every import inside a function under ``root``."""
    found = []
    for path in sorted(root.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for function in ast.walk(tree):
            if not isinstance(function, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            for node in ast.walk(function):
                if isinstance(node, ast.Import):
                    found += [(path, node.lineno, alias.name) for alias in node.names]
                elif isinstance(node, ast.ImportFrom):
                    module = "." * node.level + (node.module or "")
                    found.append((path, node.lineno, module))
    # an import in a nested function is found once per enclosing function: keep each once
    return sorted(set(found))


def main(argv: list[str]) -> None:
    listing = "--list" in argv
    args = [a for a in argv if a != "--list"]
    root = Path(args[0] if args else Path(__file__).resolve().parents[1] / "ergsim")
    found = function_imports(root)
    if listing:
        for path, line, module in found:
            print(f"{path.relative_to(root.parent)}:{line}: {module}")
    per = Counter(path.relative_to(root).parts[0].removesuffix(".py") for path, _, _ in found)
    for name, count in sorted(per.items()):
        print(f"{name:<24}{count:>5}")
    print(f"{'total':<24}{len(found):>5}")


if __name__ == "__main__":
    main(sys.argv[1:])
