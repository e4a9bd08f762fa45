"""What the one reader's checks cost: read_document against the bare parser, in the same run.

Usage: python bench/bench_documents.py [--repeat N] [--locations N] [--states N]

Writes two generated files to a temporary folder: a YAML map of N locations (default 10,000,
a lattice with its corridors) and a JSON chain MDP of N states (default 60,000, ~11 MB), then
times, fastest of --repeat runs (default 3):
  baseline  the bare parser: json.loads / yaml.load with libyaml's CSafeLoader (SafeLoader if absent)
  reader    explainable_nav.core.documents.read_document (regular-file check, size limit, UTF-8,
            depth and alias scan, duplicate keys, the check of every value)
and prints each beside the baseline with the ratio. Each figure is the fastest of the runs of
this one invocation; on a loaded machine run it again before comparing across commits.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from typing import Callable

import yaml

from explainable_nav.core.documents import read_document

LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def map_text(n: int) -> str:
    side = max(2, int(n ** 0.5))
    locs = [{"id": f"l{i}_{j}", "x": float(i), "y": float(j), "area": "public"}
            for i in range(side) for j in range(side)][:n]
    ids = {(loc["x"], loc["y"]) for loc in locs}
    cors = [{"from": f"l{i}_{j}", "to": f"l{i + 1}_{j}", "density": "clear"}
            for i in range(side) for j in range(side) if (i + 1.0, float(j)) in ids and (float(i), float(j)) in ids]
    return yaml.safe_dump({"name": "lattice", "locations": locs, "corridors": cors}, sort_keys=False)


def chain_text(n: int) -> str:
    tr = [{"state": f"s{i}", "action": "go", "next": {f"s{i + 1}" if i + 1 < n else "g": 0.9, f"s{i}": 0.1},
           "qa": {"time": 1}} for i in range(n)]
    return json.dumps({"criterion": "total", "initial": "s0", "goals": ["g"],
                       "qas": [{"name": "time", "kind": "standard", "unit": "second"}], "transitions": tr})


def fastest(fn: Callable[[], object], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure; the fastest counts (default 3)")
    ap.add_argument("--locations", type=int, default=10_000, help="locations of the YAML map (default 10000)")
    ap.add_argument("--states", type=int, default=60_000, help="states of the JSON chain MDP (default 60000)")
    args = ap.parse_args()
    print(f"YAML loader: {LOADER.__name__}; fastest of {args.repeat} runs each")
    with tempfile.TemporaryDirectory() as d:
        files = {"yaml map": (Path(d) / "map.yaml", map_text(args.locations),
                              lambda text: yaml.load(text, Loader=LOADER)),
                 "json chain": (Path(d) / "chain.json", chain_text(args.states), json.loads)}
        for name, (path, text, parse) in files.items():
            path.write_text(text, encoding="utf-8")
            base = fastest(lambda: parse(path.read_text(encoding="utf-8")), args.repeat)
            ours = fastest(lambda: read_document(path), args.repeat)
            print(f"{name:10s} {len(text) / 2**20:6.1f} MB  baseline {base:7.3f} s  reader {ours:7.3f} s  "
                  f"ratio {ours / base:5.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
