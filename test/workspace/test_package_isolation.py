"""Each package builds in a fresh workspace of its own and installs what it ships.

A package is copied (not linked: a path leaving its folder then finds nothing, as in a release
tarball or another workspace) into <tmp>/<package>/src and built alone with colcon, without
--symlink-install; its rhothetaphi dependencies come from the underlay, this repository's
install/ (`make test` sources env.sh).  Its share/ folder must then hold its package.xml and
the files it ships (parameter files, launch files, robot descriptions), lib/<package> its
executables, and the installed package must find its own files without the source tree.
"""

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / "src"
PACKAGES = sorted(p.parent.name for p in SRC.glob("*/setup.py"))

#: package -> files its share/<package> folder must hold (besides package.xml).
SHIPPED = {
    "rhothetaphi_model": ["config/robots/rhothetaphi.yaml"],
    "rhothetaphi_description": [
        "urdf/rhothetaphi.urdf",
        "config/controllers.yaml",
        "rviz/rhothetaphi.rviz",
    ],
    "rhothetaphi_bringup": [
        "config/controller.yaml",
        "config/simulator.yaml",
        "launch/paper_experiment.launch.py",
    ],
}


def console_scripts(setup_py: Path) -> list[str]:
    """Executable names of setup.py's console_scripts ("name = module:function")."""
    names = []
    for node in ast.walk(ast.parse(setup_py.read_text())):
        text = node.value if isinstance(node, ast.Constant) else None
        if isinstance(text, str) and "=" in text and ":" in text:
            names.append(text.split("=")[0].strip())
    return sorted(names)


def test_shipped_files_are_in_the_source_packages():
    for package, files in SHIPPED.items():
        for relative in files:
            assert (SRC / package / relative).is_file(), f"src/{package}/{relative}"
    stray = sorted(str(p) for p in (REPO / "config").rglob("*") if p.is_file())
    assert not stray, f"config/ belongs to the packages that install it: {stray}"


@pytest.fixture(scope="module")
def isolated_installs(tmp_path_factory):
    """{package: install prefix} after building each package alone in its own workspace."""
    if shutil.which("colcon") is None:
        pytest.skip("colcon not on PATH (source env.sh)")
    installs = {}
    for package in PACKAGES:
        workspace = tmp_path_factory.mktemp(package)
        shutil.copytree(
            SRC / package,
            workspace / "src" / package,
            ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"),
        )
        result = subprocess.run(
            ["colcon", "build", "--event-handlers", "console_stderr-"],
            cwd=workspace,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert result.returncode == 0, f"{package}:\n{result.stdout}\n{result.stderr}"
        installs[package] = workspace / "install" / package
    return installs


@pytest.mark.parametrize("package", PACKAGES)
def test_a_package_built_alone_installs_its_files(isolated_installs, package):
    prefix = isolated_installs[package]
    share = prefix / "share" / package
    assert (share / "package.xml").is_file()
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / package).is_file()
    missing = [f for f in SHIPPED.get(package, []) if not (share / f).is_file()]
    assert not missing, f"{share} lacks {missing}"
    for name in console_scripts(SRC / package / "setup.py"):
        assert (prefix / "lib" / package / name).is_file(), f"lib/{package}/{name}"


def installed_python(prefix: Path, code: str) -> subprocess.CompletedProcess:
    """Run `code` with the isolated install of a package first on the path, outside the repo."""
    site = next(prefix.glob("lib/python3*/site-packages"))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), *sys.path[1:]])}
    return subprocess.run(
        [sys.executable, "-c", code],
        cwd=prefix,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_the_installed_model_finds_its_robot_description(isolated_installs):
    prefix = isolated_installs["rhothetaphi_model"]
    result = installed_python(
        prefix,
        "import rhothetaphi_model, rhothetaphi_model.paths as p; "
        "print(rhothetaphi_model.__file__); print(p.default_robot_file())",
    )
    assert result.returncode == 0, result.stderr
    module, robot = result.stdout.split()
    assert Path(module).is_relative_to(prefix)  # the isolated install, not src/
    assert Path(robot) == prefix / "share" / "rhothetaphi_model" / "config" / "robots" / (
        "rhothetaphi.yaml"
    )


def test_the_installed_description_finds_its_files(isolated_installs):
    """The URDF, controllers and RViz files of the isolated install, not of src/."""
    prefix = isolated_installs["rhothetaphi_description"]
    result = installed_python(
        prefix,
        "import rhothetaphi_description as d; "
        "print(d.__file__); print(d.urdf_file()); print(d.controllers_file()); "
        "print(d.rviz_file()); print(len(d.robot_description('gz')))",
    )
    assert result.returncode == 0, result.stderr
    module, urdf, controllers, rviz, _ = result.stdout.split()
    assert Path(module).is_relative_to(prefix)
    share = prefix / "share" / "rhothetaphi_description"
    assert (Path(urdf), Path(controllers), Path(rviz)) == (
        share / "urdf" / "rhothetaphi.urdf",
        share / "config" / "controllers.yaml",
        share / "rviz" / "rhothetaphi.rviz",
    )
