#!/usr/bin/env python3
"""Markdown tables for docs/records/precision-15-tasks.md from the JSON files
docs/records/precision/run.sh writes.

usage: python3 docs/records/precision/table.py [docs/records/precision]
"""
import json
import sys
from pathlib import Path

root = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/records/precision")
LEVELS = [0, 5, 10, 20]
SWEEP = [0, 1, 2, 3, 5, 7, 10, 15, 20]
GOAL = 80.0


def load(mm, deg):
    for sub in ("grid", "sweep"):
        f = root / sub / f"mm{mm}_deg{deg}.json"
        if f.exists():
            doc = json.loads(f.read_text())
            assert doc["expert_noise"] == {"mm": float(mm), "deg": float(deg)}, f
            return doc
    raise FileNotFoundError(f"mm{mm}_deg{deg}")


base = load(0, 0)
tasks = list(base["tasks"])
print(f"episodes per task and cell: {base['episodes']} x {base['repeats']} repeat, "
      f"evaluation seed {base['seed']}\n")


def success(doc, t):
    return doc["tasks"][t]["success_mean"]


def num(v):
    # 200 episodes give multiples of 0.5 %: show the half, never round across the goal.
    return f"{v:.1f}".removesuffix(".0")


def fmt(v):
    return num(v) if v >= GOAL else f"*{num(v)}*"


# Combined grid: one row per task, one column per (mm, deg).
cells = [(m, d) for m in LEVELS for d in LEVELS]
docs = {c: load(*c) for c in cells}
print("Success % (rows: task; columns: position std mm / rotation std deg; *italic*: below 80 %)\n")
print("| task | " + " | ".join(f"{m}/{d}" for m, d in cells) + " |")
print("|---|" + "---:|" * len(cells))
for t in tasks:
    print(f"| {t} | " + " | ".join(fmt(success(docs[c], t)) for c in cells) + " |")
print("| **mean** | " + " | ".join(f"**{docs[c]['mean']:.0f}**" for c in cells) + " |")
print()

# One axis at a time, finer.
sweep_mm = {m: load(m, 0) for m in SWEEP}
sweep_deg = {d: load(0, d) for d in SWEEP}


def largest(docs_by_level, t):
    """The largest level such that it and every smaller level keep >= GOAL."""
    best = None
    for level in SWEEP:
        if success(docs_by_level[level], t) < GOAL:
            break
        best = level
    return best


for name, unit, by in (("position only (rotation std 0)", "mm", sweep_mm),
                       ("rotation only (position std 0)", "deg", sweep_deg)):
    print(f"Success %, {name}\n")
    print(f"| task | " + " | ".join(f"{s} {unit}" for s in SWEEP) + " |")
    print("|---|" + "---:|" * len(SWEEP))
    for t in tasks:
        print(f"| {t} | " + " | ".join(fmt(success(by[s], t)) for s in SWEEP) + " |")
    print()

print("Largest noise keeping >= 80 % success (and at every smaller level), and how the "
      "failures at 10 mm / 10 deg end\n")
print("| task | position alone (mm) | rotation alone (deg) | both (S mm and S deg) | "
      "success at 10/10 | of its failures: invalid action |")
print("|---|---:|---:|---:|---:|---:|")
for t in tasks:
    both = None
    for s in LEVELS:
        if success(docs[(s, s)], t) < GOAL:
            break
        both = s
    r = docs[(10, 10)]["tasks"][t]
    fails = r["episodes"] - round(r["success_mean"] * r["episodes"] / 100)
    inv = f"{100 * r['invalid_actions'] / fails:.0f} %" if fails else "-"
    def show(v, next_level):
        # None: even the noiseless expert is below the goal; 0: the first noisy level fails.
        return "-" if v is None else (f"< {next_level}" if v == 0 else str(v))

    print(f"| {t} | {show(largest(sweep_mm, t), SWEEP[1])} | "
          f"{show(largest(sweep_deg, t), SWEEP[1])} | {show(both, LEVELS[1])} | "
          f"{num(r['success_mean'])} | {inv} |")
