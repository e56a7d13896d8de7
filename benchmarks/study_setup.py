"""What the study scripts share (study_pose.py, study_control.py, bench_study_scale.py): the
repository's src/ packages importable without `colcon build`, as test/conftest.py makes them
for the tests.  Call ``source_packages()`` before importing them; the study runner's backend
options are rhothetaphi_bringup.study_runner.add_backend_options (shared with `study reach`).
"""

from __future__ import annotations

import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
PACKAGES = (
    "rhothetaphi_model",
    "rhothetaphi_ros",
    "rhothetaphi_control",
    "rhothetaphi_sim",
    "rhothetaphi_bringup",
)


def source_packages() -> None:
    """Put src/<package> of every package of PACKAGES first on sys.path (once each)."""
    for package in PACKAGES:
        path = str(REPO / "src" / package)
        if path not in sys.path:
            sys.path.insert(0, path)
