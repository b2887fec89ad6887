#!/usr/bin/env python3
"""The include graph against the floors of docs/architecture.md.

Floors, bottom up: rt, base (with idl's topic types), platform, components, drivers, deploy, and
tests/ on top. A file may include a module of its own floor or one below, never one above; within
the library code (include/ and src/), modules must not include each other in a cycle. Includes are
read from the `#include "tissuetrack/<module>/..."` lines and from relative includes ("../x.hpp"),
which are resolved to the folder they point into; link dependencies from the `tissuetrack::<name>`
targets each module's CMakeLists.txt names.

Usage: check_layers.py SOURCE_DIR      exit 0 when the graph keeps to the floors, 1 with a list
       check_layers.py --self-test     a small tree with a break of each kind must be caught
"""
import re
import sys
import tempfile
from pathlib import Path

FLOORS = ["rt", "base", "platform", "components", "drivers", "deploy", "tests"]
FLOOR_OF_TOP = {"rt": "rt", "idl": "base", "base": "base", "platform": "platform",
                "components": "components", "drivers": "drivers", "deploy": "deploy", "tests": "tests"}
SOURCE_SUFFIXES = {".hpp", ".cpp", ".h", ".c", ".cc"}
INCLUDE = re.compile(r'^\s*#\s*include\s+["<]([^">]+)[">]')
LIBRARY = re.compile(r'tt_add_library\(\s*([A-Za-z0-9_]+)|add_library\(\s*tissuetrack::([A-Za-z0-9_]+)\s+ALIAS')
TARGET = re.compile(r'tissuetrack::([A-Za-z0-9_]+)')


def module_of(path: Path, root: Path):
    """(floor, module folder) of a file under root, e.g. ('platform', 'platform/replay')."""
    parts = path.relative_to(root).parts
    top = parts[0]
    if top not in FLOOR_OF_TOP:
        return None
    floor = FLOOR_OF_TOP[top]
    if top in ("rt", "idl") or len(parts) < 3:
        return floor, top
    return floor, f"{top}/{parts[1]}"


def public_modules(root: Path):
    """The module folder that owns each public header prefix tissuetrack/<name>/."""
    owners = {}
    for inc in root.glob("**/include/tissuetrack/*"):
        if "build" in inc.relative_to(root).parts[0] or not inc.is_dir():
            continue
        owner = module_of(inc, root)
        if owner:
            owners.setdefault(inc.name, owner)
    return owners


def library_modules(root: Path):
    """The module folder that defines each library target tissuetrack::<name>."""
    owners = {}
    for cm in root.glob("**/CMakeLists.txt"):
        if cm.relative_to(root).parts[0].startswith("build"):
            continue
        owner = module_of(cm, root)
        if owner:
            for plain, alias in LIBRARY.findall(cm.read_text(errors="replace")):
                owners.setdefault(plain or alias, owner)
    return owners


def check(root: Path) -> list:
    owners = public_modules(root)
    libraries = library_modules(root)
    problems, edges = [], {}
    files = [p for top in FLOOR_OF_TOP for p in (root / top).glob("**/*")
             if p.suffix in SOURCE_SUFFIXES and p.is_file()]
    for f in sorted(files):
        here = module_of(f, root)
        if not here:
            continue
        library_code = {"include", "src"} & set(f.relative_to(root).parts)
        for n, line in enumerate(f.read_text(errors="replace").splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            target = m.group(1)
            if target.startswith("tissuetrack/"):
                name = target.split("/")[1]
                there = owners.get(name)
            elif target.startswith("../"):
                resolved = (f.parent / target).resolve()
                there = module_of(resolved, root) if resolved.is_relative_to(root) else None
            else:
                continue
            if not there or there[1] == here[1]:
                continue
            if FLOORS.index(there[0]) > FLOORS.index(here[0]):
                problems.append(f"{f.relative_to(root)}:{n}: {here[1]} (floor {here[0]}) includes "
                                f"{target} of {there[1]} (floor {there[0]}, above it)")
            if library_code:
                edges.setdefault(here[1], set()).add(there[1])

    for cm in sorted(p for top in FLOOR_OF_TOP for p in (root / top).glob("**/CMakeLists.txt")):
        here = module_of(cm, root)
        if not here:
            continue
        for n, line in enumerate(cm.read_text(errors="replace").splitlines(), 1):
            for name in TARGET.findall(line.split("#")[0]):
                there = libraries.get(name)
                if not there or there[1] == here[1]:
                    continue
                if FLOORS.index(there[0]) > FLOORS.index(here[0]):
                    problems.append(f"{cm.relative_to(root)}:{n}: {here[1]} (floor {here[0]}) links "
                                    f"tissuetrack::{name} of {there[1]} (floor {there[0]}, above it)")
                if "tests" not in cm.relative_to(root).parts:
                    edges.setdefault(here[1], set()).add(there[1])  # links count for cycles too

    # Cycles between modules in library code (depth-first search, each cycle reported once).
    seen_cycles, state = set(), {}

    def visit(node, stack):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == "open":
                cycle = stack[stack.index(nxt):]
                key = frozenset(cycle)
                if key not in seen_cycles:
                    seen_cycles.add(key)
                    problems.append("cycle between modules (includes or links): " + " -> ".join(cycle + [nxt]))
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = "done"

    for node in sorted(edges):
        if node not in state:
            visit(node, [])

    if not problems:
        modules = sorted({m for m in edges} | {m for v in edges.values() for m in v})
        print(f"check_layers: {len(files)} files, {len(modules)} modules, "
              f"{sum(len(v) for v in edges.values())} module dependencies; every include and link keeps "
              "to its floor, no cycle")
    return problems


def self_test() -> int:
    """A tree with one break of each kind; every one must be reported, and a clean tree passes."""
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)

        def write(rel, text):
            (root / rel).parent.mkdir(parents=True, exist_ok=True)
            (root / rel).write_text(text)

        write("rt/include/tissuetrack/rt/clock.hpp", "#pragma once\n")
        write("base/config/include/tissuetrack/config/yaml.hpp", '#include "tissuetrack/rt/clock.hpp"\n')
        write("base/config/CMakeLists.txt", "tt_add_library(config PUBLIC_LIBS tissuetrack::rt)\n")
        write("components/fem/include/tissuetrack/fem/model.hpp", '#include "tissuetrack/config/yaml.hpp"\n')
        write("components/fem/CMakeLists.txt", "tt_add_library(fem PUBLIC_LIBS tissuetrack::config)\n")
        write("components/pose/src/pose.cpp", '#include "tissuetrack/fem/model.hpp"\n')
        if check(root):
            print("self-test: a clean tree was reported")
            return 1
        write("rt/src/clock.cpp", '#include "tissuetrack/config/yaml.hpp"\n')                 # upward include
        write("platform/replay/tests/t.cpp", '#include "../../../components/fem/include/tissuetrack/fem/model.hpp"\n')
        write("platform/replay/CMakeLists.txt", "tt_add_library(replay PUBLIC_LIBS tissuetrack::fem)\n")  # upward link
        write("components/fem/src/model.cpp", '#include "tissuetrack/pose/pose.hpp"\n')       # cycle fem <-> pose
        write("components/pose/include/tissuetrack/pose/pose.hpp", "#pragma once\n")
        write("platform/v4l2/src/v4l2.cpp", "#include <tissuetrack/fem/model.hpp>\n")          # angle brackets
        write("components/labelling/CMakeLists.txt",
              "add_library(tt_level INTERFACE)\nadd_library(tissuetrack::labelling_level ALIAS tt_level)\n")
        write("base/frame/CMakeLists.txt", "tt_add_library(frame PUBLIC_LIBS tissuetrack::labelling_level)\n")  # alias
        write("drivers/sim/CMakeLists.txt", "tt_add_library(sim PUBLIC_LIBS tissuetrack::sources)\n")      # link cycle
        write("drivers/sources/CMakeLists.txt", "tt_add_library(sources PUBLIC_LIBS tissuetrack::sim)\n")
        found = check(root)
        expected = ["rt/src/clock.cpp:1", "platform/replay/tests/t.cpp:1", "platform/replay/CMakeLists.txt:1",
                    "components/fem", "platform/v4l2/src/v4l2.cpp:1", "base/frame/CMakeLists.txt:1", "drivers/sim"]
        cycles = [p for p in found if p.startswith("cycle between modules")]
        if len(cycles) < 2:
            print("self-test: expected the include cycle fem <-> pose and the link cycle sim <-> sources, found: " +
                  "; ".join(cycles))
            return 1
        missing = [e for e in expected if not any(e in p for p in found)]
        if missing:
            print("self-test: not caught: " + ", ".join(missing))
            return 1
    print("check_layers self-test: upward includes (quoted, relative, angle brackets), upward links (also to an "
          "ALIAS target), an include cycle and a link cycle are caught")
    return 0


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == "--self-test":
        return self_test()
    problems = check(Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve())
    if problems:
        print("check_layers: the include graph breaks the floors (docs/architecture.md):")
        for p in problems:
            print("  " + p)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
