"""One search for every shipped file (rhothetaphi_model.paths.package_file): source tree,
merged and isolated install prefixes."""

from pathlib import Path

import pytest
from rhothetaphi_model.paths import package_file
from rhothetaphi_ros.parameter_files import packaged_config_file

from rhothetaphi_model import default_robot_file

SRC = Path(__file__).resolve().parents[2] / "src"


def test_the_source_tree_files_are_found():
    assert default_robot_file() == SRC / "rhothetaphi_model/config/robots/rhothetaphi.yaml"
    assert (
        packaged_config_file("simulator.yaml") == SRC / "rhothetaphi_bringup/config/simulator.yaml"
    )


@pytest.mark.parametrize(
    "layout",
    [
        "install/rhothetaphi_bringup/share/rhothetaphi_bringup/config/x.yaml",  # isolated
        "install/share/rhothetaphi_bringup/config/x.yaml",  # merged
    ],
)
def test_an_install_prefix_is_found_from_another_package(tmp_path, layout):
    """From rhothetaphi_model's installed module to bringup's share folder (on main only
    the source tree and the ament index were searched for the parameter files)."""
    target = tmp_path / layout
    target.parent.mkdir(parents=True)
    target.write_text("x: 1\n")
    start = tmp_path / "install/rhothetaphi_model/lib/python3/site-packages/rhothetaphi_model"
    start.mkdir(parents=True)
    found = package_file("rhothetaphi_bringup", "config/x.yaml", start=start / "paths.py")
    assert found == target


def test_a_missing_file_lists_where_it_was_looked_for(tmp_path):
    with pytest.raises(FileNotFoundError, match="rhothetaphi_bringup/config/none.yaml not found"):
        package_file("rhothetaphi_bringup", "config/none.yaml", start=tmp_path / "a.py")
