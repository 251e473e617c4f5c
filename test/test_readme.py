"""README's parameter tables are generated from the nodes' declarations and must be current."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

WS = Path(__file__).resolve().parents[1]


def test_parameter_tables_are_current():
    done = subprocess.run([sys.executable, str(WS / "tools" / "readme_tables.py"), "--check"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


def test_readme_starts_with_the_two_commands():
    text = (WS / "README.md").read_text()
    first_block = text.split("```")[1]
    assert "make demo" in first_block and "make test" in first_block
