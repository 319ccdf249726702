#!/usr/bin/env python3
"""The library's import graph between its top-level modules (src/<module>/ or src/<module>.rs),
read from every `crate::<module>` path in the code outside tests. Prints the edges and exits 1 when
the graph has a cycle, naming it. Used by scripts/test.sh."""

import pathlib
import re
import sys

SRC = pathlib.Path(__file__).resolve().parent.parent / "src"
PATH = re.compile(r"\bcrate::([a-z_][a-z0-9_]*)")
# `use crate::{a, b::c}` groups.
GROUP = re.compile(r"\bcrate::\{([^;]*)\}", re.S)


def top_module(file: pathlib.Path) -> str | None:
    rel = file.relative_to(SRC)
    if rel.parts[0] in ("main.rs", "cli.rs", "lib.rs"):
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


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
