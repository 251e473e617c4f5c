"""`make bench`: run every benchmarks/bench_*.py in its own process, each writing out/bench/<name>.json.

Benchmarks are measurements, not tests: they never fail on a slow machine; they print what they
measured next to the target, and README's tables quote them. A benchmark that crashes makes this
runner exit non-zero (its output is shown).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/bench", help="directory for the JSON results")
    parser.add_argument("names", nargs="*", help="run only these (e.g. core bridge loop)")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scripts = sorted(HERE.glob("bench_*.py"))
    if args.names:
        scripts = [s for s in scripts if s.stem.removeprefix("bench_") in args.names]
    failed = []
    for script in scripts:
        print(f"== {script.stem}", flush=True)
        t0 = time.monotonic()
        done = subprocess.run([sys.executable, str(script), "--out", str(out)])
        print(f"== {script.stem}: exit {done.returncode} after {time.monotonic() - t0:.1f} s", flush=True)
        if done.returncode != 0:
            failed.append(script.stem)
    for result in sorted(out.glob("*.json")):
        print(f"{result.name}: {json.dumps(json.loads(result.read_text()))[:400]}")
    if failed:
        print(f"benchmarks that failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
