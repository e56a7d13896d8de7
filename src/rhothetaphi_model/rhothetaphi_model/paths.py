"""Where the packages' shipped files live (source tree or installed share directory).

One search for every shipped file: the robot descriptions of this package
(``default_robot_file``) and the nodes' parameter files of rhothetaphi_bringup
(rhothetaphi_ros.parameter_files.packaged_config_file) are both found by ``package_file``.
"""

from pathlib import Path

ROBOT_FILE_NAME = "rhothetaphi.yaml"


def package_file(package: str, relative: str | Path, start: Path | None = None) -> Path:
    """``<package>/<relative>`` (e.g. ``config/robots/rhothetaphi.yaml``) of a package of ours.

    Looks upwards from this module (or from `start`), in every folder for the source tree's
    ``<package>/<relative>`` (src/<package>/...), a merged install prefix's
    ``share/<package>/<relative>`` and an isolated one's ``<package>/share/<package>/
    <relative>``; falls back to the ament index (found at run time: no import of `package`).
    Raises FileNotFoundError listing the places searched if none holds the file.
    """
    relative = Path(relative)
    here = Path(__file__) if start is None else Path(start)
    searched = []
    forms = (
        Path(package) / relative,
        Path("share") / package / relative,
        Path(package) / "share" / package / relative,
    )
    for origin in (here.resolve(), here.absolute()):
        for folder in origin.parents:
            for form in forms:
                candidate = folder / form
                if candidate.is_file():
                    return candidate
                searched.append(str(candidate))
    try:  # an install the search above does not reach (another prefix, a release)
        from ament_index_python.packages import get_package_share_directory

        candidate = Path(get_package_share_directory(package)) / relative
        if candidate.is_file():
            return candidate
        searched.append(str(candidate))
    except Exception:  # noqa: BLE001 - ament index missing or package not installed
        pass
    raise FileNotFoundError(
        f"{package}/{relative} not found; searched: {', '.join(dict.fromkeys(searched))}"
    )


def default_robot_file() -> Path:
    """Path of ``config/robots/rhothetaphi.yaml``, the RHOTHETAPHI description (package_file)."""
    return package_file("rhothetaphi_model", Path("config") / "robots" / ROBOT_FILE_NAME)
