#!/usr/bin/env python3
"""Lists dependency cycles between sibling modules of a Rust crate.

Two sibling modules (files or folders under one parent module) are in a cycle when code in
each one's subtree names an item of the other's, directly or through further siblings:
`crate::a::X` from inside `b` and `crate::b::Y` (or `super::b::Y`) from inside `a`. A parent
naming its children, or a child naming its ancestors, is layering, not a cycle. Paths are read
from `use` declarations and from `crate::` / `super::` / `self::` paths in code (comments and
string literals are skipped); re-exports through an ancestor are not followed.

Usage: module_cycles.py SRC_DIR [SRC_DIR ...]   (each a crate's `src` folder)
Exits 1 when any cycle is found, after listing each with one reference per edge.
"""

import re
import sys
from pathlib import Path


def module_path(src: Path, file: Path) -> tuple:
    """The module path of a file: src/lib.rs -> (), src/a.rs and src/a/mod.rs -> ('a',)."""
    parts = list(file.relative_to(src).with_suffix("").parts)
    if parts in (["lib"], ["main"]):
        return ()
    if parts[-1] == "mod":
        parts = parts[:-1]
    return tuple(parts)


def strip_comments_and_strings(text: str) -> str:
    """Blanks comments, string and char literals, keeping offsets and newlines."""
    out = list(text)
    i, n = 0, len(text)

    def blank(a, b):
        for k in range(a, b):
            if out[k] != "\n":
                out[k] = " "

    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            blank(i, j)
            i = j
        elif text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            blank(i, j)
            i = j
        elif c == "r" and re.match(r'r#*"', text[i:i + 10]) and (i == 0 or not text[i - 1].isalnum()):
            hashes = re.match(r'r(#*)"', text[i:]).group(1)
            end = text.find('"' + hashes, i + len(hashes) + 2)
            end = n if end < 0 else end + 1 + len(hashes)
            blank(i, end)
            i = end
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            blank(i, j + 1)
            i = j + 1
        elif c == "'" and re.match(r"'(\\.|[^\\'])'", text[i:i + 4]):
            m = re.match(r"'(\\.|[^\\'])'", text[i:])
            blank(i, i + len(m.group(0)))
            i += len(m.group(0))
        else:
            i += 1
    return "".join(out)


def expand_use_tree(tree: str) -> list:
    """`a::{b, c::{d, e}}` -> ['a::b', 'a::c::d', 'a::c::e'] (aliases and globs dropped)."""
    tree = re.sub(r"\s+", "", tree)
    depth, parts, start = 0, [], 0
    brace = tree.find("{")
    if brace < 0:
        return [re.sub(r"as\w+$", "", tree).rstrip(":*")]
    prefix, inner = tree[:brace], tree[brace + 1:tree.rfind("}")]
    for k, ch in enumerate(inner):
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(inner[start:k])
            start = k + 1
    parts.append(inner[start:])
    paths = []
    for p in parts:
        if not p:
            continue
        for sub in expand_use_tree(p):
            paths.append((prefix + sub).rstrip(":"))
    return paths


def references(text: str):
    """Yields (offset, path) for each crate-relative path in a file's code."""
    for m in re.finditer(r"\buse\s+((?:crate|super|self)\b[^;]*);", text):
        for path in expand_use_tree(m.group(1)):
            yield m.start(), path
    code = re.sub(r"\buse\s+(?:crate|super|self)\b[^;]*;", lambda m: " " * len(m.group(0)), text)
    for m in re.finditer(r"\b(?:crate|super|self)(?:::\w+)+", code):
        yield m.start(), m.group(0)


def inline_modules(text: str):
    """(start, end, name) of each inline `mod name { ... }` block."""
    blocks = []
    for m in re.finditer(r"\bmod\s+(\w+)\s*\{", text):
        depth, j = 1, m.end()
        while j < len(text) and depth:
            depth += {"{": 1, "}": -1}.get(text[j], 0)
            j += 1
        blocks.append((m.start(), j, m.group(1)))
    return blocks


def resolve(path: str, here: tuple, modules: set) -> tuple:
    """The deepest known module a path names, seen from module `here`."""
    segs = path.split("::")
    base = list(here)
    if segs[0] == "crate":
        base, segs = [], segs[1:]
    else:
        while segs and segs[0] in ("super", "self"):
            if segs[0] == "super":
                base = base[:-1]
            segs = segs[1:]
    target = tuple(base)
    for s in segs:
        if target + (s,) in modules:
            target += (s,)
        else:
            break
    return target


def sibling_edges(src: Path):
    files = sorted(src.rglob("*.rs"))
    mods = {module_path(src, f): f for f in files}
    modules = set(mods)
    edges = {}
    for mod, file in mods.items():
        text = strip_comments_and_strings(file.read_text())
        blocks = inline_modules(text)
        for off, path in references(text):
            inner = tuple(name for (a, b, name) in blocks if a < off < b)
            target = resolve(path, mod + inner, modules)
            common = 0
            while common < min(len(mod), len(target)) and mod[common] == target[common]:
                common += 1
            if common == len(mod) or common == len(target):
                continue  # ancestor or descendant: layering
            parent = mod[:common]
            a, b = mod[common], target[common]
            line = text.count("\n", 0, off) + 1
            edges.setdefault(parent, {}).setdefault(a, {}).setdefault(
                b, f"{file.relative_to(src)}:{line} {path}")
    return edges


def cycles(graph: dict) -> list:
    """Strongly connected components with more than one node (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def main() -> int:
    found = 0
    for arg in sys.argv[1:]:
        src = Path(arg)
        for parent, graph in sorted(sibling_edges(src).items()):
            for comp in cycles(graph):
                found += 1
                where = "::".join(("crate",) + parent)
                print(f"{src}: cycle under {where}: {' <-> '.join(comp)}")
                for a in comp:
                    for b, ref in sorted(graph[a].items()):
                        if b in comp:
                            print(f"    {a} -> {b}: {ref}")
    print(f"{found} module cycle(s)")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
