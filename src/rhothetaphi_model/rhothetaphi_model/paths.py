"""Where the shipped robot descriptions live (source tree or installed share directory)."""

from pathlib import Path

ROBOT_FILE_NAME = "rhothetaphi.yaml"
_RELATIVE_CANDIDATES = (
    Path("config") / "robots",  # source tree: src/rhothetaphi_model/config/robots
    Path("share") / "rhothetaphi_model" / "config" / "robots",  # colcon install prefix
)


def default_robot_file() -> Path:
    """Path of ``config/robots/rhothetaphi.yaml``, the RHOTHETAPHI description.

    Looks upwards from this module for the source tree's ``config/robots`` and for an install
    prefix's ``share/rhothetaphi_model/config/robots``; falls back to the ament index.
    Raises FileNotFoundError (listing the places searched) if none holds the file.
    """
    here = Path(__file__)
    searched = []
    for start in (here.resolve(), here.absolute()):
        for folder in start.parents:
            for relative in _RELATIVE_CANDIDATES:
                candidate = folder / relative / ROBOT_FILE_NAME
                if candidate.is_file():
                    return candidate
                searched.append(str(candidate))
    try:  # installed workspace without the source tree beside it
        from ament_index_python.packages import get_package_share_directory

        share = Path(get_package_share_directory("rhothetaphi_model"))
        candidate = share / "config" / "robots" / ROBOT_FILE_NAME
        if candidate.is_file():
            return candidate
        searched.append(str(candidate))
    except Exception:  # noqa: BLE001 - ament index missing or package not installed
        pass
    raise FileNotFoundError(
        f"{ROBOT_FILE_NAME} not found; searched: {', '.join(dict.fromkeys(searched))}"
    )
