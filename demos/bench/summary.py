#!/usr/bin/env python3
"""Prints the results of `cargo bench --bench misalloc` as Markdown tables.

Reads target/criterion/**/new/{benchmark,estimates}.json (criterion's own
output). Times are criterion's median per iteration, divided by the
elements per iteration where a benchmark declares a throughput, so every
time is per call. Ratios are to the baseline measured in the same run.

    cargo bench --bench misalloc && python3 demos/bench/summary.py
"""

import json
import pathlib
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")
results = {}
for bench in root.glob("**/new/benchmark.json"):
    meta = json.loads(bench.read_text())
    est = json.loads((bench.parent / "estimates.json").read_text())
    per = meta.get("throughput", {}) or {}
    elements = per.get("Elements", 1)
    median = est["median"]
    results[meta["full_id"]] = (
        median["point_estimate"] / elements,
        median["confidence_interval"]["lower_bound"] / elements,
        median["confidence_interval"]["upper_bound"] / elements,
    )


def ns(x):
    return f"{x:.1f}" if x < 100 else f"{x:.0f}"


def cell(key):
    t, lo, hi = results[key]
    return f"{ns(t)} ({ns(lo)}–{ns(hi)})"


print("| N | baseline ns/sample | record ns/sample | record / baseline |")
print("|---:|---:|---:|---:|")
for n in (2, 3, 4, 8, 16):
    b, r = f"record/baseline/{n}", f"record/record/{n}"
    if b in results and r in results:
        print(f"| {n} | {cell(b)} | {cell(r)} | {results[r][0] / results[b][0]:.1f}× |")

# Rule::Optimal against MEq, same run.
print()
print("| call | N | MEq, ns | Optimal, ns | Optimal / MEq |")
print("|---|---:|---:|---:|---:|")
for n in (2, 3, 4, 8, 16):
    m, o = f"record/record/{n}", f"record/record_optimal/{n}"
    if m in results and o in results:
        print(f"| record (per sample) | {n} | {cell(m)} | {cell(o)} | {results[o][0] / results[m][0]:.2f}× |")
for n in (3, 16):
    m, o = f"update/{n}/MEq", f"update/{n}/Optimal"
    if m in results and o in results:
        print(f"| update | {n} | {cell(m)} | {cell(o)} | {results[o][0] / results[m][0]:.2f}× |")

print()
print("| call | N = 3, ns | N = 16, ns |")
print("|---|---:|---:|")
rules = ["Equal", "InverseVariance", "SigmaEq", "MEq", "InverseSecondMoment", "MEqEfficient", "Optimal"]
rows = [(f"update, {r}", f"update/3/{r}", f"update/16/{r}") for r in rules]
rows += [
    ("select from u", "select/3/from_u", "select/16/from_u"),
    ("select_rng (XorShift)", "select/3/from_rng", "select/16/from_rng"),
    ("XorShift next_u64 alone", "select/3/rng_alone", "select/16/rng_alone"),
    ("sample_budget(1000, 0)", "budget/3/sample_budget_1000", "budget/16/sample_budget_1000"),
    ("sample_budget(1000, 4)", "budget/3/sample_budget_1000_min_4", "budget/16/sample_budget_1000_min_4"),
    ("cost_budget(1000.0)", "budget/3/cost_budget_1000", "budget/16/cost_budget_1000"),
    ("merge", "merge/3", "merge/16"),
]
for name, a, b in rows:
    if a in results and b in results:
        print(f"| {name} | {cell(a)} | {cell(b)} |")
