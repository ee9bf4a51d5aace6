"""No import cycles between the crate's source files: every `super::`/`crate::` path outside
comments and test modules is an edge from its file's module to the module it names (paths to a
module's own ancestors excluded: a parent declares its children), and the graph has no cycle.
Shared types live in a module below both users instead."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PATH = re.compile(r"\b(super|crate)::((?:\w+::)*\w+)")


def module_of(path: Path) -> tuple[str, ...]:
    parts = path.relative_to(ROOT / "src").with_suffix("").parts
    return parts[:-1] if parts[-1] in ("mod", "lib") else parts


def edges(sources: dict[tuple[str, ...], str]) -> dict[tuple[str, ...], set[tuple[str, ...]]]:
    graph = {}
    for me, text in sources.items():
        text = text.split("#[cfg(test)]\nmod tests")[0]
        code = "\n".join(line.split("//")[0] for line in text.splitlines())
        deps = set()
        for m in PATH.finditer(code):
            start = list(me[:-1]) if m.group(1) == "super" else []
            path = start + m.group(2).split("::")
            for k in range(len(path), 0, -1):
                target = tuple(path[:k])
                if target in sources:
                    if target != me and me[: len(target)] != target:
                        deps.add(target)
                    break
        graph[me] = deps
    return graph


def cycle(graph) -> list[tuple[str, ...]] | None:
    state: dict[tuple[str, ...], int] = {}
    stack: list[tuple[str, ...]] = []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == 1:
                return stack[stack.index(dep):] + [dep]
            if dep not in state:
                found = visit(dep)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_the_crate_has_no_import_cycles():
    sources = {module_of(p): p.read_text() for p in (ROOT / "src").rglob("*.rs")}
    found = cycle(edges(sources))
    assert found is None, "import cycle: " + " -> ".join("::".join(m) for m in found)


def test_the_checker_finds_a_cycle():
    """The same check on a made-up pair of files that use each other."""
    sources = {
        ("model", "a"): "use super::b::B;\npub struct A;",
        ("model", "b"): "// use super::c::C; (a comment: no edge)\nuse super::a::A;\npub struct B;",
        ("model", "c"): "pub struct C;",
        ("model",): "pub mod a;\npub mod b;\npub mod c;",
    }
    assert cycle(edges(sources)) == [("model", "a"), ("model", "b"), ("model", "a")]
    sources[("model", "b")] = "use super::c::C;\npub struct B;"
    assert cycle(edges(sources)) is None
