"""A package's setup.py installs only files from its own folder.

colcon runs setup.py in the package's folder; a path such as `../../config/*.yaml` then
depends on where the package sits: in another workspace (or a release tarball) the glob
silently matches nothing and the installed package lacks its files.

Each package installs the files of its own folder: rhothetaphi_model its config/robots,
rhothetaphi_bringup its config/ and launch/ (issue 11).
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
SETUPS = sorted(SRC.glob("*/setup.py"))


def paths_outside_the_package(setup_py: Path) -> list[str]:
    """String constants of setup.py that name a path leaving the package folder."""
    folder = setup_py.parent.resolve()
    tree = ast.parse(setup_py.read_text())
    # "share/" + package_name + "/launch": a tail of a joined string is no path of its own
    tails = {id(n.right) for n in ast.walk(tree) if isinstance(n, ast.BinOp)}
    tails |= {id(v) for n in ast.walk(tree) if isinstance(n, ast.JoinedStr) for v in n.values}
    outside = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in tails:
            text = node.value
            target = (folder / text).resolve()
            leaves = ".." in Path(text).parts and not target.is_relative_to(folder)
            if text.startswith(("/", "~")) or leaves:
                outside.append(f"line {node.lineno}: {text!r}")
    return outside


@pytest.mark.parametrize("setup_py", SETUPS, ids=[path.parent.name for path in SETUPS])
def test_setup_installs_only_files_of_its_package(setup_py):
    assert paths_outside_the_package(setup_py) == []


def test_paths_outside_are_found(tmp_path):
    package = tmp_path / "src" / "pkg"
    package.mkdir(parents=True)
    setup_py = package / "setup.py"
    setup_py.write_text(
        'data_files=[("share/pkg", glob("../../config/*.yaml")), ("share/pkg", ["x/../y"]),'
        ' ("share/pkg/launch", glob("launch/*.py")), ("share/pkg", ["/etc/x"]),'
        ' ("share/" + name + "/config", glob("config/*.yaml")), (f"share/{name}/launch", [])]\n'
    )
    assert paths_outside_the_package(setup_py) == [
        "line 1: '../../config/*.yaml'",
        "line 1: '/etc/x'",
    ]
