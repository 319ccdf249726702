#!/usr/bin/env python3
"""The library's import graph between its top-level modules (src/<module>/ or src/<module>.rs),
read from every `crate::<module>` path in the code outside tests, and between its files (every
`crate::`, `super::` and `self::` path resolved to the file that defines it). Prints the top-level
edges and exits 1 when either graph has a cycle, naming it: a circle between two files of one
folder fails as one between folders does. A folder's `mod.rs` may use what the folder holds (it is
the folder's face), and a `pub use` re-export is no dependency. The binary (`main.rs` and its
command line in `cli/`) sits on top of the library and is not part of it. Used by scripts/test.sh."""

import pathlib
import re
import sys

SRC = pathlib.Path(__file__).resolve().parent.parent.parent / "src"
PATH = re.compile(r"\bcrate::([a-z_][a-z0-9_]*)")
# `use crate::{a, b::c}` groups.
GROUP = re.compile(r"\bcrate::\{([^;]*)\}", re.S)


def top_module(file: pathlib.Path) -> str | None:
    rel = file.relative_to(SRC)
    if rel.parts[0] in ("main.rs", "cli", "lib.rs"):
        return None
    return rel.parts[0].removesuffix(".rs")


def without_tests(text: str) -> str:
    """The code before a file's `#[cfg(test)]` module (unit tests may import anything), without
    comments (a doc link is no dependency)."""
    code = text.split("#[cfg(test)]", 1)[0]
    return re.sub(r"//[^\n]*", "", code)


def edges() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for file in sorted(SRC.rglob("*.rs")):
        module = top_module(file)
        if module is None:
            continue
        text = without_tests(file.read_text())
        used = set(PATH.findall(text))
        for group in GROUP.findall(text):
            used |= {item.strip().split("::")[0] for item in group.split(",") if item.strip()}
        targets = graph.setdefault(module, set())
        targets |= {u for u in used if u != module and u not in ("VERSION", "MUJOCO_VERSION")}
    return graph


ModulePath = tuple[str, ...]
# `crate::a::b`, `super::super::c`, `self::d`, their `::{…}` groups and `::*` globs.
RELATIVE = re.compile(r"\b(?:crate|super|self)(?:::\{[^;]*?\}|::\*|(?:::[A-Za-z_][A-Za-z0-9_]*)+(?:::\{[^;]*?\}|::\*)?)", re.S)
REEXPORT = re.compile(r"\bpub(?:\([^)]*\))?\s+use\s[^;]*;")


def module_of(file: pathlib.Path) -> ModulePath:
    parts = file.relative_to(SRC).with_suffix("").parts
    return parts[:-1] if parts[-1] == "mod" else parts


def flatten(path: str) -> list[str]:
    """`a::{b, c::{d, e}}` → `a::b`, `a::c::d`, `a::c::e`."""
    path = re.sub(r"\s", "", path).removesuffix("::*")
    head, brace, body = path.partition("::{")
    if not brace:
        return [path]
    items, depth, item = [], 0, ""
    for ch in body[:-1]:
        depth += (ch == "{") - (ch == "}")
        if ch == "," and depth == 0:
            items.append(item)
            item = ""
        else:
            item += ch
    items.append(item)
    return [flat for item in items if item for flat in flatten(f"{head}::{item}")]


def file_edges() -> dict[ModulePath, set[ModulePath]]:
    files = {module_of(f): f for f in SRC.rglob("*.rs") if top_module(f) is not None}

    def defining_file(path: list[str]) -> ModulePath | None:
        for n in range(len(path), 0, -1):
            if tuple(path[:n]) in files:
                return tuple(path[:n])
        return None

    graph: dict[ModulePath, set[ModulePath]] = {}
    for module, file in files.items():
        text = REEXPORT.sub("", without_tests(file.read_text()))
        targets = graph.setdefault(module, set())
        for found in RELATIVE.findall(text):
            for path in flatten(found):
                first, *rest = path.split("::")
                if first == "crate":
                    absolute = rest
                elif first == "self":
                    absolute = [*module, *rest]
                else:
                    base = list(module[:-1])
                    while rest and rest[0] == "super":
                        base, rest = base[:-1], rest[1:]
                    absolute = base + rest
                target = defining_file(absolute)
                inside = file.name == "mod.rs" and target is not None and target[: len(module)] == module
                if target is not None and target != module and not inside:
                    targets.add(target)
    return graph


def find_cycle(graph: dict) -> list | None:
    state: dict = {}
    stack: list = []

    def visit(node) -> list | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def main() -> int:
    graph = edges()
    for module in sorted(graph):
        print(f"{module} -> {', '.join(sorted(graph[module])) or '(nothing)'}")
    cycle = find_cycle(graph)
    if cycle:
        print("cycle: " + " -> ".join(cycle), file=sys.stderr)
        return 1
    print("no cycle between the library's top-level modules")
    cycle = find_cycle(file_edges())
    if cycle:
        print("cycle between files: " + " -> ".join("src/" + "/".join(m) for m in cycle), file=sys.stderr)
        return 1
    print("no cycle between its files")
    return 0


if __name__ == "__main__":
    sys.exit(main())
