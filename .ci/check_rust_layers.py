#!/usr/bin/env python3
"""The Rust crate's top-level modules point one way: no cycle, no arrow against the layer order.

Each top-level module of ``rust/`` (``foo.rs`` or ``foo/``) is a node; an arrow ``a -> b`` is a
``crate::b`` path (``use crate::b::...``, ``crate::b::f()``, ``$crate::b``) anywhere in ``a``'s
files, comments excluded. A module may use modules of its own layer or the layers above it in
``LAYERS`` (written top = lowest); an arrow to a later layer, or a cycle, fails.

Usage: ``python .ci/check_rust_layers.py [rust_dir]`` (default: ``rust`` next to ``.ci``).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

# lowest first; a module may use only modules of its own or an earlier layer
LAYERS: list[set[str]] = [
    {"lanes", "kernel", "mdh"},
    {"customized"},
    {"model"},
    {"kinematics"},
    {"dynamics"},
    {"integrate", "plant"},
    {"observer", "momentum", "faults", "decision"},
    {"sim"},
    {"batch", "codegen"},
    {"python"},
]

CRATE_PATH = re.compile(r"(?:\$crate|\bcrate)::([a-z_][a-z0-9_]*)")
USE_GROUP = re.compile(r"\buse\s+crate::\{([^}]*)\}", re.S)


def strip_comments(text: str) -> str:
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return "\n".join(line.split("//", 1)[0] for line in text.splitlines())


def modules(root: Path) -> dict[str, list[Path]]:
    mods: dict[str, list[Path]] = {}
    for p in sorted(root.iterdir()):
        if p.is_file() and p.suffix == ".rs" and p.stem not in ("lib", "main"):
            mods[p.stem] = [p]
        elif p.is_dir() and (p / "mod.rs").exists():
            mods[p.name] = sorted(p.rglob("*.rs"))
    return mods


def graph(root: Path) -> dict[str, set[str]]:
    mods = modules(root)
    edges: dict[str, set[str]] = {m: set() for m in mods}
    for m, files in mods.items():
        for f in files:
            text = strip_comments(f.read_text())
            targets = set(CRATE_PATH.findall(text))
            for group in USE_GROUP.findall(text):
                targets |= {t.strip().split("::")[0] for t in group.split(",") if t.strip()}
            edges[m] |= {t for t in targets if t in mods and t != m}
    return edges


def layer_of(m: str) -> int:
    for i, layer in enumerate(LAYERS):
        if m in layer:
            return i
    raise SystemExit(f"module `{m}` is in no layer of {Path(__file__).name}: add it to LAYERS")


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for t in sorted(edges[m]):
            if state.get(t) == 1:
                return stack[stack.index(t) :] + [t]
            if t not in state and (c := visit(t)):
                return c
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(edges):
        if m not in state and (c := visit(m)):
            return c
    return None


def check(root: Path) -> list[str]:
    edges = graph(root)
    problems = []
    if cycle := find_cycle(edges):
        problems.append("cycle: " + " -> ".join(cycle))
    for m in sorted(edges):
        for t in sorted(edges[m]):
            if layer_of(t) > layer_of(m):
                problems.append(f"upward arrow: {m} (layer {layer_of(m)}) -> {t} (layer {layer_of(t)})")
    return problems


def main() -> int:
    root = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent / "rust"
    problems = check(root)
    for p in problems:
        print(p)
    if not problems:
        edges = graph(root)
        print(f"rust layers ok: {len(edges)} modules, {sum(map(len, edges.values()))} arrows, none up")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
