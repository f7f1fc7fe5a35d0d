#!/usr/bin/env python3
"""Self time of a `perf record` profile grouped into op classes.

Reads `perf report --stdio --no-children --sort symbol` text on stdin and prints each class's
share of all samples, with the top symbols of each, as a Markdown table (and `--json` as JSON).
The classes follow the issue's: matrix products, exponentials (softmax, cross-entropy),
GELU's erf, other element-wise kernels, reductions, copies and reshapes, memory (page faults of
fresh buffers, zeroing, the allocator), convolutions, the renderer, threading, and the rest.
Symbols are matched by name, so a class is the kernel that did the work, not the model part
that asked for it (a softmax's subtraction counts as element-wise).
"""

import json
import re
import sys

CLASSES = [
    ("matmul (gemm)", r"gemm|matmul"),
    ("exp (softmax, CE)", r"expf|exp_|xflowf|softmax"),
    ("erf (GELU)", r"(?<!p)erf|gelu"),
    ("conv / deconv", r"conv|im2col|col2im"),
    ("reduction", r"reduce|sum_dim|max_dim|mean_dim|argmax|cumsum"),
    ("copy / reshape", r"memmove|memcpy|copy_|permute|transpose|gather|slice|cat_"),
    ("memory (page faults, zeroing, malloc)",
     r"clear_page|page_fault|do_anonymous_page|handle_mm_fault|memset|malloc|free|_int_|"
     r"alloc_|folio|mem_cgroup|memcg|lruvec|mas_walk|unmap|mmap|munmap|zap_|rmqueue|"
     r"get_page_from_freelist|filled_typed|access_error|tlb|release_pages"),
    ("element-wise", r"unary_op|binary_op|scalar_op|zip|run_vectorized|vectorize|call_mut|"
     r"comparison|mask_"),
    ("render (host)", r"tvve_render|render_view|rasteris"),
    ("threads / scheduler", r"rayon|spin|futex|sched|switch|crossbeam|park"),
]


def classify(symbol):
    for name, pattern in CLASSES:
        if re.search(pattern, symbol):
            return name
    return "other"


def main():
    rows = {}
    total = 0.0
    for line in sys.stdin:
        m = re.match(r"\s*([\d.]+)%\s+\[[.k]\]\s+(.*?)\s*$", line)
        if not m:
            continue
        share, symbol = float(m.group(1)), m.group(2).split("  ")[0].strip()
        total += share
        cls = rows.setdefault(classify(symbol), {"share": 0.0, "symbols": []})
        cls["share"] += share
        cls["symbols"].append((share, symbol))
    ordered = sorted(rows.items(), key=lambda kv: -kv[1]["share"])
    if "--json" in sys.argv:
        print(json.dumps({k: round(v["share"], 2) for k, v in ordered}, indent=2))
        return
    print("| op class | share of samples | top symbols |")
    print("|---|---:|---|")
    for name, cls in ordered:
        top = ", ".join(f"`{s[:48]}` {p:.1f}%" for p, s in sorted(cls["symbols"])[::-1][:3])
        print(f"| {name} | {cls['share']:.1f} % | {top} |")
    print(f"\n(samples listed: {total:.1f} % of all)")


if __name__ == "__main__":
    main()
