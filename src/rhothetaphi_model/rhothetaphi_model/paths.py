"""Where the shipped files of a package live (source tree or installed share directory)."""

from pathlib import Path

ROBOT_FILE_NAME = "rhothetaphi.yaml"


def package_file(package: str, relative, anchor) -> Path:
    """Path of the file ``relative`` (e.g. ``config/robots/rhothetaphi.yaml``) that ``package``
    ships, found from ``anchor``, a module file of that package.

    Looks upwards from the anchor for the source tree's ``<folder>/<relative>`` and for an
    install prefix's ``share/<package>/<relative>``; falls back to the ament index.
    Raises FileNotFoundError (listing the places searched) if none holds the file.
    """
    relative = Path(relative)
    candidates = (relative, Path("share") / package / relative)
    anchor = Path(anchor)
    searched = []
    for start in (anchor.resolve(), anchor.absolute()):
        for folder in start.parents:
            for candidate in (folder / c for c in candidates):
                if candidate.is_file():
                    return candidate
                searched.append(str(candidate))
    try:  # installed workspace without the source tree beside it
        from ament_index_python.packages import get_package_share_directory

        candidate = Path(get_package_share_directory(package)) / relative
        if candidate.is_file():
            return candidate
        searched.append(str(candidate))
    except Exception:  # noqa: BLE001 - ament index missing or package not installed
        pass
    raise FileNotFoundError(
        f"{relative.name} not found; searched: {', '.join(dict.fromkeys(searched))}"
    )


def default_robot_file() -> Path:
    """Path of ``config/robots/rhothetaphi.yaml``, the RHOTHETAPHI description (see
    ``package_file``)."""
    return package_file("rhothetaphi_model", Path("config") / "robots" / ROBOT_FILE_NAME, __file__)
