"""How long a rule base takes to compile, and what k(x) costs, as it grows.

    python benchmarks/bench_compile.py                    # 10, 20, 50 rules; baseline too
    python benchmarks/bench_compile.py --rules 100,300,500 --no-baseline

Each size is a zero-order TSK system of --inputs inputs (5 Gaussian sets each,
product `and`) and R rules, each rule naming a set of every input, drawn with a
fixed seed: the shape of the paper's FLC2, larger. Every figure comes from a
fresh process with an empty kernel cache (fzc's helpers stay cached, as on any
machine after its first compile): the seconds `Module.compile` plus `warm()`
take (every entry point, k(x)'s call_nb included), then the best of 5 x 2000
calls of k(x). The baseline is the same run with the row path's tables written
out whatever their length (`rowpath._UNROLL_MAX` 2000, fzc before it was 64),
side by side, with the ratio. Prints the figures; asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
BASELINE = 2000  # the old limit: every table written out

CHILD = r"""
import json, sys, time, timeit
import numpy as np
import fzc.compile.rowpath as RP
if sys.argv[2] != "default":
    RP._UNROLL_MAX = int(sys.argv[2])
import fzc
m = fzc.load(sys.argv[1])
t = time.perf_counter()
k = m.compile(m.systems[0].name).warm()
seconds = time.perf_counter() - t
x = np.linspace(1.0, 9.0, len(k.inputs))
call = min(timeit.repeat(lambda: k(x), number=2000, repeat=5)) / 2000
print(json.dumps({"compile": seconds, "call_us": call * 1e6, "limit": RP._UNROLL_MAX}))
"""


def rule_file(rules: int, inputs: int, seed: int = 1) -> str:
    """The text of a system of `inputs` inputs and `rules` rules (see above)."""
    rng = np.random.default_rng(seed)
    lines = [f"system big{rules}: tsk 0", "  and: product", "  defuzzify: weighted_average", ""]
    for i in range(inputs):
        lines.append(f"  input x{i} in [0, 10]")
        lines += [f"    s{j} = gauss({j * 2.5:g}, 1.5)" for j in range(5)]
    lines += ["  output y in [0, 1]", ""]
    for r in range(rules):
        cond = " and ".join(f"x{i} is s{rng.integers(5)}" for i in range(inputs))
        lines.append(f"  rule {r + 1}: if {cond} then y = {rng.uniform():.3f}")
    return "\n".join(lines) + "\n"


def measure(path: Path, limit: str) -> dict:
    env = dict(os.environ, FZC_CACHE_DIR=tempfile.mkdtemp(prefix="fzc-bench-kernels-"))
    out = subprocess.run([sys.executable, "-c", CHILD, str(path), limit], env=env,
                         check=True, capture_output=True, text=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rules", default="10,20,50", help="rule counts, comma-separated")
    ap.add_argument("--inputs", type=int, default=6)
    ap.add_argument("--no-baseline", action="store_true",
                    help="skip the written-out baseline (it takes minutes from 50 rules)")
    a = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="fzc-bench-compile-"))
    print(f"{a.inputs} inputs x 5 Gaussian sets, product `and`; each figure a fresh process "
          "with an empty kernel cache")
    head = f"{'rules':>6} {'entries':>8} {'compile s':>10} {'k(x) us':>8}"
    if not a.no_baseline:
        head += f" {'baseline s':>11} {'k(x) us':>8} {'compile ratio':>14} {'k(x) ratio':>11}"
    print(head)
    for r in (int(v) for v in a.rules.split(",")):
        path = tmp / f"big{r}.fz"
        path.write_text(rule_file(r, a.inputs))
        new = measure(path, "default")
        row = f"{r:>6} {r * a.inputs:>8} {new['compile']:>10.1f} {new['call_us']:>8.2f}"
        if not a.no_baseline:
            old = measure(path, str(BASELINE))
            row += (f" {old['compile']:>11.1f} {old['call_us']:>8.2f}"
                    f" {new['compile'] / old['compile']:>14.2f}"
                    f" {new['call_us'] / old['call_us']:>11.2f}")
        print(row, flush=True)


if __name__ == "__main__":
    main()
