"""A package's setup.py installs only files from its own folder.

colcon runs setup.py in the package's folder; a path such as `../../config/*.yaml` then
depends on where the package sits: in another workspace (or a release tarball) the glob
silently matches nothing and the installed package lacks its files.

rhothetaphi_control and rhothetaphi_model still install the workspace's config/ that way; moving
those files into the packages is pending (issue 11, the lead's decision), hence the strict
xfail: once they are moved this test passes, and the marker must go.
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
SETUPS = sorted(SRC.glob("*/setup.py"))
OUTSIDE = {"rhothetaphi_control", "rhothetaphi_model"}  # pending the move of config/


def paths_outside_the_package(setup_py: Path) -> list[str]:
    """String constants of setup.py that name a path leaving the package folder."""
    folder = setup_py.parent.resolve()
    outside = []
    for node in ast.walk(ast.parse(setup_py.read_text())):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            text = node.value
            target = (folder / text).resolve()
            leaves = ".." in Path(text).parts and not target.is_relative_to(folder)
            if text.startswith(("/", "~")) or leaves:
                outside.append(f"line {node.lineno}: {text!r}")
    return outside


@pytest.mark.parametrize(
    "setup_py",
    [
        pytest.param(
            path,
            id=path.parent.name,
            marks=[pytest.mark.xfail(strict=True, reason="config/ not yet moved (issue 11)")]
            if path.parent.name in OUTSIDE
            else [],
        )
        for path in SETUPS
    ],
)
def test_setup_installs_only_files_of_its_package(setup_py):
    assert paths_outside_the_package(setup_py) == []


def test_paths_outside_are_found(tmp_path):
    package = tmp_path / "src" / "pkg"
    package.mkdir(parents=True)
    setup_py = package / "setup.py"
    setup_py.write_text(
        'data_files=[("share/pkg", glob("../../config/*.yaml")), ("share/pkg", ["x/../y"]),'
        ' ("share/pkg/launch", glob("launch/*.py")), ("share/pkg", ["/etc/x"])]\n'
    )
    assert paths_outside_the_package(setup_py) == [
        "line 1: '../../config/*.yaml'",
        "line 1: '/etc/x'",
    ]
