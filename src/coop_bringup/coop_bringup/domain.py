"""Fresh ROS 2 domains for experiments and tests, so that two runs on one machine never meet.

A run claims a ``ROS_DOMAIN_ID`` by taking an exclusive ``flock`` on
``$TMPDIR/coop-ros-domains/<id>.lock`` and keeps it until it releases the claim (or its process
dies: the kernel drops the lock). Ids come from the range that is safe for Fast DDS on Linux
(1..101; 0 is the default domain that ad-hoc users sit on, ids above 101 collide with the
ephemeral port range, see ROS 2's "The ROS_DOMAIN_ID" article). Discovery is limited to this host
with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (Jazzy), so a lab network does not see test
traffic and test traffic does not see the lab.
"""

from __future__ import annotations

import fcntl
import os
import random
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

DOMAIN_RANGE = range(1, 102)


@dataclass
class DomainClaim:
    """An exclusively held ROS domain id; release it with :meth:`release` (or use ``with``)."""

    domain_id: int
    _fd: int = field(repr=False)

    def env(self, base: dict[str, str] | None = None, *, localhost_only: bool = True) -> dict[str, str]:
        """A copy of ``base`` (default ``os.environ``) with this domain (and localhost discovery)."""
        out = dict(os.environ if base is None else base)
        out["ROS_DOMAIN_ID"] = str(self.domain_id)
        if localhost_only:
            out["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        return out

    def release(self) -> None:
        """Give the id back (idempotent)."""
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> "DomainClaim":
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def lock_dir() -> Path:
    path = Path(os.environ.get("COOP_DOMAIN_LOCK_DIR", Path(tempfile.gettempdir()) / "coop-ros-domains"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def claim_domain(candidates: range = DOMAIN_RANGE, seed: int | None = None) -> DomainClaim:
    """Claim a free domain id from ``candidates`` (tried in a random order, seeded by the pid).

    Raises:
        RuntimeError: every id of the range is held by another run on this machine.
    """
    ids = list(candidates)
    random.Random(os.getpid() if seed is None else seed).shuffle(ids)
    directory = lock_dir()
    for domain_id in ids:
        fd = os.open(directory / f"{domain_id}.lock", os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        return DomainClaim(domain_id, fd)
    raise RuntimeError(f"all ROS domain ids {candidates.start}..{candidates.stop - 1} are in use "
                       f"on this machine (lock files in {directory})")
