"""Write the nodes' parameter tables into docs/NODES.md from their schemas.

    python -m rhothetaphi_bringup.parameter_docs [--check] [docs/NODES.md]

Each table sits between ``<!-- parameters: NODE -->`` and ``<!-- /parameters: NODE -->``;
everything outside the markers is left as it is.  The schemas are the ones the nodes declare
from: the simulator's SIMULATOR_PARAMETERS (rhothetaphi_sim.parameters) and the controller's
PARAMETER_DESCRIPTIONS (rhothetaphi_control.parameters) followed by its node parameters
(rhothetaphi_ros.ros_parameters.NODE_PARAMETERS).  ``--check`` writes nothing and exits 1
when the file differs from the schemas (test/workspace/test_parameter_docs.py runs it).
It lives in bringup: the one package that may import both node packages.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from rhothetaphi_ros.parameter_schema import markdown_table

#: The repository's docs/NODES.md when run from the source tree (symlink install included).
DEFAULT_FILE = Path(__file__).resolve().parents[3] / "docs" / "NODES.md"


def schemas() -> dict[str, tuple]:
    """{node name: its parameter descriptions, in declaration order}."""
    from rhothetaphi_control.parameters import PARAMETER_DESCRIPTIONS
    from rhothetaphi_ros.ros_parameters import NODE_PARAMETERS
    from rhothetaphi_sim.parameters import SIMULATOR_PARAMETERS

    return {
        "simulator": tuple(SIMULATOR_PARAMETERS),
        "controller": (*PARAMETER_DESCRIPTIONS.values(), *NODE_PARAMETERS),
    }


def render(text: str, tables: dict[str, tuple]) -> str:
    """`text` with each node's marked block replaced by its table (ValueError if a marker
    pair is missing)."""
    for node, descriptions in tables.items():
        pattern = re.compile(
            rf"(<!-- parameters: {node} -->\n).*?(<!-- /parameters: {node} -->)", re.DOTALL
        )
        if not pattern.search(text):
            raise ValueError(
                f"no '<!-- parameters: {node} -->' ... '<!-- /parameters: {node} -->' block"
            )
        table = markdown_table(descriptions)
        text = pattern.sub(lambda m, t=table: m.group(1) + t + m.group(2), text)
    return text


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m rhothetaphi_bringup.parameter_docs", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("file", nargs="?", type=Path, default=DEFAULT_FILE)
    parser.add_argument("--check", action="store_true", help="exit 1 if the file is stale")
    args = parser.parse_args(argv)
    try:
        text = args.file.read_text(encoding="utf-8")
        new = render(text, schemas())
    except (OSError, ValueError) as error:
        print(f"parameter_docs: error: {args.file}: {error}", file=sys.stderr)
        return 2
    if new == text:
        return 0
    if args.check:
        print(
            f"parameter_docs: {args.file} differs from the parameter schemas; regenerate it "
            f"with `python -m rhothetaphi_bringup.parameter_docs {args.file}`",
            file=sys.stderr,
        )
        return 1
    args.file.write_text(new, encoding="utf-8")
    print(f"parameter_docs: wrote {args.file}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
