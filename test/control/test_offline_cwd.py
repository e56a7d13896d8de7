"""The offline loop's default parameter files are found from any working directory."""

import json
import os
import subprocess
import sys


def test_offline_defaults_work_outside_the_repository(tmp_path):
    source_paths = [
        p
        for p in sys.path
        if p.endswith(
            (
                "rhothetaphi_model",
                "rhothetaphi_ros",
                "rhothetaphi_control",
                "rhothetaphi_sim",
                "rhothetaphi_bringup",
            )
        )
    ]
    result = subprocess.run(
        [sys.executable, "-m", "rhothetaphi_bringup.offline", "--duration", "0.5"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(source_paths)},
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout.strip().splitlines()[-1])
    assert summary["final_q"]["alpha1"] > -1.5707963267948966  # it moved from the start
