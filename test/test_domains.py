"""Two suites at once never see each other's topics: each claims its own ROS domain id."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from coop_bringup.domain import claim_domain

HELPER = str(Path(__file__).parent / "helpers" / "pubsub.py")


def test_claims_are_exclusive(tmp_path, monkeypatch):
    monkeypatch.setenv("COOP_DOMAIN_LOCK_DIR", str(tmp_path))
    claims = [claim_domain(range(1, 6), seed=i) for i in range(5)]
    assert sorted(c.domain_id for c in claims) == [1, 2, 3, 4, 5]
    with pytest.raises(RuntimeError, match="in use"):
        claim_domain(range(1, 6))
    claims[2].release()
    again = claim_domain(range(1, 6))
    assert again.domain_id == claims[2].domain_id
    for c in claims + [again]:
        c.release()


def test_claim_is_dropped_when_its_process_dies(tmp_path, monkeypatch):
    monkeypatch.setenv("COOP_DOMAIN_LOCK_DIR", str(tmp_path))
    code = ("import os, sys; from coop_bringup.domain import claim_domain; "
            "c = claim_domain(range(7, 8)); print(c.domain_id, flush=True); os._exit(0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**__import__('os').environ, "COOP_DOMAIN_LOCK_DIR": str(tmp_path)})
    assert out.stdout.strip() == "7", out.stderr
    claim = claim_domain(range(7, 8))  # the dead process' lock is gone
    assert claim.domain_id == 7
    claim.release()


@pytest.mark.integration
def test_two_concurrent_suites_are_isolated():
    """Two publisher/subscriber pairs on the SAME topic name, each in its own claimed domain:
    every subscriber receives only its own suite's messages (seeded differently)."""
    a, b = claim_domain(), claim_domain()
    try:
        assert a.domain_id != b.domain_id
        procs = {}
        for name, claim, seed in (("a", a, 1), ("b", b, 2)):
            env = claim.env()
            procs[name] = (
                subprocess.Popen([sys.executable, HELPER, "sub", "/coop_test/shared", "coop_msgs/msg/WrenchBank", "6", "8"],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env),
                subprocess.Popen([sys.executable, HELPER, "pub", "/coop_test/shared", "coop_msgs/msg/WrenchBank", str(seed), "3"],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env),
            )
        results = {}
        for name, (sub, pub) in procs.items():
            out, _ = sub.communicate(timeout=60)
            pub.communicate(timeout=30)
            results[name] = (sub.returncode, out.splitlines())
        # each subscriber waited for 6 messages but only its own 3 exist in its domain -> timeout (3)
        for name in ("a", "b"):
            code, lines = results[name]
            assert code == 3, f"suite {name} received messages of the other suite"
            assert len(lines) == 3
        assert set(results["a"][1]).isdisjoint(results["b"][1])
    finally:
        a.release()
        b.release()
