"""A ROS_DOMAIN_ID of this process's own: two runs on one machine never share a domain.

`ensure_domain()` keeps an explicit ROS_DOMAIN_ID (the user's choice); otherwise it reserves
the first free domain by holding an exclusive lock on `<tmp>/rhothetaphi-ros-domains/<id>.lock`
for the rest of the process's life, and exports it, so every child process (nodes, recorder)
joins that domain.  A crashed run's lock goes with its process: nothing is left to clean up.
Discovery is kept on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) unless chosen.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from pathlib import Path

#: Domains tried, in order from a pid-dependent start (0 and 102+ are left to other users).
DOMAIN_RANGE = range(1, 101)
#: Largest domain id DDS can map to ports.
MAX_DOMAIN_ID = 232
LOCK_FOLDER = Path(tempfile.gettempdir()) / "rhothetaphi-ros-domains"

_held_locks: list = []  # open lock files: closing one would free its domain


def reserve_domain_id() -> int:
    """Lock and return a free domain id from DOMAIN_RANGE; RuntimeError if all are taken."""
    LOCK_FOLDER.mkdir(parents=True, exist_ok=True)
    ids = list(DOMAIN_RANGE)
    start = os.getpid() % len(ids)
    for domain in ids[start:] + ids[:start]:
        handle = open(LOCK_FOLDER / f"{domain}.lock", "w")  # noqa: SIM115 - held open on purpose
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        _held_locks.append(handle)
        return domain
    raise RuntimeError(
        f"every ROS domain in {DOMAIN_RANGE.start}..{DOMAIN_RANGE.stop - 1} is "
        f"held by another run (locks in {LOCK_FOLDER})"
    )


def ensure_domain() -> int:
    """The ROS_DOMAIN_ID in force for this process and its children (reserved if unset)."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    explicit = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if explicit:
        if not (explicit.isdigit() and int(explicit) <= MAX_DOMAIN_ID):
            raise ValueError(
                f"ROS_DOMAIN_ID={explicit!r} is not a ROS domain: expected an integer "
                f"0-{MAX_DOMAIN_ID} (or unset it to get a free one)"
            )
        return int(explicit)
    domain = reserve_domain_id()
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    return domain
