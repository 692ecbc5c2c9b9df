#!/usr/bin/env python3
"""The module import graph of src/: no cycle, and the two sides of the wire apart.

Every `crate::…`, `super::…` and `self::…` path in a source file (comments and string
literals excluded) is an edge from that file's module to the longest module the path names
(a file: `a/b.rs` or `a/b/mod.rs` is module `a::b`). A file's reference to its own
ancestors (`super::` from a child to the `mod.rs` that declares it) counts like any other.
Test code (a file declared under `#[cfg(test)]`, and an inline `#[cfg(test)] mod … { … }`)
is left out: tests may pair anything. Exits 1 and names the cycle or the crossing.

Usage: python3 .ci/imports.py [SRC_DIR]
"""
import re
import sys
from pathlib import Path

# Non-test code of one side never names the other (ARCHITECTURE.md: link and the mock
# vehicle each use wire, never each other).
APART = [("link", "mock")]


def module_of(rel):
    parts = list(rel.with_suffix("").parts)
    if parts[-1] == "mod":
        parts.pop()
    if parts in (["lib"], ["main"]):
        return ()
    return tuple(parts)


def strip(text):
    """Comments, string and char literals out; the code's shape kept."""
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    text = re.sub(r'r(#*)".*?"\1', '""', text, flags=re.S)
    text = re.sub(r'"(\\.|[^"\\])*"', '""', text, flags=re.S)
    text = re.sub(r"'(\\.|[^'\\])'", "' '", text)
    return re.sub(r"//[^\n]*", "", text)


def without_test_blocks(code):
    """The code with every `#[cfg(test)] mod name { … }` block removed."""
    out, i = [], 0
    for m in re.finditer(r"#\[cfg\(test\)\]\s*(pub(\([^)]*\))?\s+)?mod\s+\w+\s*\{", code):
        if m.start() < i:
            continue
        out.append(code[i : m.start()])
        depth, j = 1, m.end()
        while depth and j < len(code):
            depth += {"{": 1, "}": -1}.get(code[j], 0)
            j += 1
        i = j
    out.append(code[i:])
    return "".join(out)


def main():
    src = Path(sys.argv[1] if len(sys.argv) > 1 else "src")
    files = {module_of(p.relative_to(src)): p for p in sorted(src.rglob("*.rs"))}
    code = {m: strip(p.read_text()) for m, p in files.items()}
    # Files declared as `#[cfg(test)] mod name;` (and everything under them) are tests.
    tests = set()
    for m, c in code.items():
        for d in re.finditer(r"#\[cfg\(test\)\]\s*(pub(\([^)]*\))?\s+)?mod\s+(\w+)\s*;", c):
            tests.add(m + (d.group(3),))
    def is_test(m):
        return any(m[: len(t)] == t for t in tests)

    edges = {}
    for m, c in code.items():
        if is_test(m):
            continue
        c = without_test_blocks(c)
        here = m if files[m].stem == "mod" or m == () else m  # module of this file
        targets = set()
        for ref in re.finditer(r"\b(crate|super|self)((?:::\w+)+)", c):
            head, names = ref.group(1), ref.group(2).split("::")[1:]
            if head == "crate":
                base = ()
            elif head == "self":
                base = here
            else:
                base = here[:-1]
                while names and names[0] == "super":
                    base, names = base[:-1], names[1:]
            path = base + tuple(names)
            # The longest prefix that is a module file.
            for k in range(len(path), -1, -1):
                if path[:k] in files:
                    t = path[:k]
                    break
            if t != m and not is_test(t):
                targets.add(t)
        edges[m] = targets

    name = lambda m: "::".join(m) or "crate"
    failed = False
    # Cycles: depth-first search with colours.
    colour, stack = {}, []
    def visit(m):
        nonlocal failed
        colour[m] = 1
        stack.append(m)
        for t in sorted(edges.get(m, ())):
            if colour.get(t) == 1:
                cyc = stack[stack.index(t) :] + [t]
                print("cycle: " + " -> ".join(name(x) for x in cyc))
                failed = True
            elif not colour.get(t):
                visit(t)
        stack.pop()
        colour[m] = 2
    for m in sorted(edges):
        if not colour.get(m):
            visit(m)
    for a, b in APART:
        for x, y in ((a, b), (b, a)):
            for m, ts in sorted(edges.items()):
                for t in sorted(ts):
                    if m[:1] == (x,) and t[:1] == (y,):
                        print(f"crossing: {name(m)} uses {name(t)} (non-test code)")
                        failed = True
    n = sum(len(t) for t in edges.values())
    print(f"{len(edges)} non-test modules, {n} import edges: "
          + ("FAILED" if failed else "no cycle, link and mock apart"))
    sys.exit(1 if failed else 0)


main()
