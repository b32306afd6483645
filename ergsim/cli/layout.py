"""``python -m ergsim.cli.layout [SCENARIO] [OUT]``: write the Foxglove layout of a scenario's runs
(default Exp. 6 into docs/foxglove-layout.json, the layout docs/log.md describes)."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from ergsim.build import layout_for_scenario
from ergsim.log.layout import DOCS_LAYOUT, DOCS_SCENARIO, text


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    scenario = args[0] if args else DOCS_SCENARIO
    out = Path(args[1] if len(args) > 1 else DOCS_LAYOUT)
    out.write_text(text(layout_for_scenario(scenario)), encoding="utf-8")
    print(f"{out}: the Foxglove layout of {scenario}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
