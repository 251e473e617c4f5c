"""Workspace-wide pytest fixtures.

Every test that touches DDS gets its own ROS domain (``ros_domain``) with localhost-only
discovery, so two suites running at once on one machine never see each other's topics
(test/test_domains.py checks that).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

WS = Path(__file__).resolve().parent


@pytest.fixture
def workspace() -> Path:
    """The workspace root (the directory of this file)."""
    return WS


@pytest.fixture
def ros_domain(monkeypatch: pytest.MonkeyPatch):
    """A ROS_DOMAIN_ID held exclusively for this test; set in os.environ for child processes.

    In-process rclpy code should pass ``domain_id=claim.domain_id`` to ``rclpy.init``.
    """
    from coop_bringup.domain import claim_domain

    claim = claim_domain()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(claim.domain_id))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    try:
        yield claim
    finally:
        claim.release()


def pytest_report_header(config: pytest.Config) -> list[str]:
    return [f"coop workspace: {WS}", f"AMENT_PREFIX_PATH: {os.environ.get('AMENT_PREFIX_PATH', '(unset)')}"]
