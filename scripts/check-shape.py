#!/usr/bin/env python3
"""The code's shape, as issue 20 set it: no source file over 500 lines, no import circle between
sibling modules of a crate (a module using its parent is fine), no `Result<_, String>` in library
code. Exits non-zero, naming each breach."""
import os
import re
import sys
from collections import defaultdict

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
CRATES = ["controller/src", "plant/src", "hil/src", "hil/firmware/src"]
MAX_LINES = 500


def module_of(src, path):
    parts = os.path.relpath(path, src)[:-3].split(os.sep)
    return tuple(parts[:-1] if parts[-1] in ("mod", "lib", "main") else parts)


def circles(src):
    files = [os.path.join(d, f) for d, _, fs in os.walk(src) for f in fs
             if f.endswith(".rs") and os.sep + "bin" + os.sep not in os.path.join(d, f)]
    modules = {module_of(src, f): f for f in files}
    uses = defaultdict(set)
    for module, path in modules.items():
        text = re.sub(r"//[^\n]*", "", open(path, encoding="utf-8").read())
        text = re.split(r"#\[cfg\(test\)\]\s*mod tests", text)[0]
        for kind, rest in re.findall(r"\b(crate|super|self)((?:::\w+)+)", text):
            base = {"crate": (), "super": module[:-1], "self": module}[kind]
            names = rest.strip(":").split("::")
            while names and names[0] == "super":
                base, names = base[:-1], names[1:]
            target = base
            for name in names:
                if target + (name,) not in modules:
                    break
                target += (name,)
            related = target[: len(module)] == module or module[: len(target)] == target
            if not related:
                uses[module].add(target)
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in uses[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(" <-> ".join("::".join(m) or "crate" for m in component))

    for module in modules:
        if module not in index:
            visit(module)
    return found


def main():
    breaches = []
    for crate in CRATES:
        src = os.path.join(ROOT, crate)
        for d, _, fs in os.walk(src):
            for f in fs:
                if f.endswith(".rs"):
                    path = os.path.join(d, f)
                    lines = sum(1 for _ in open(path, encoding="utf-8"))
                    rel = os.path.relpath(path, ROOT)
                    if lines > MAX_LINES:
                        breaches.append(f"{rel}: {lines} lines (at most {MAX_LINES})")
                    if os.sep + "bin" + os.sep not in path:
                        for n, line in enumerate(open(path, encoding="utf-8"), 1):
                            if re.search(r"Result<[^;{]*, *String>", line):
                                breaches.append(f"{rel}:{n}: Result<_, String> in library code")
        for circle in circles(src):
            breaches.append(f"{crate}: import circle {circle}")
    for breach in breaches:
        print(f"check-shape: {breach}", file=sys.stderr)
    if breaches:
        sys.exit(1)
    print("check-shape: no file over 500 lines, no import circle, no Result<_, String> in library code")


if __name__ == "__main__":
    main()
