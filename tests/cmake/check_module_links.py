#!/usr/bin/env python3
"""Checks the firmware's module link graph against the #include lines of its sources.

Every module folder firmware/<module> is one static library needle_<module>
(firmware/CMakeLists.txt). The graph file, written by tests/cmake/CMakeLists.txt from the
targets' properties, lists each module target with its source folder, its direct link libraries
and its sources. The check fails when
  - a file of a module includes firmware/<other>/... and needle_<module> does not link
    needle_<other> directly (the layering is held by the link graph, not by chance);
  - needle_<module> links a firmware module that none of its files include;
  - a firmware file includes hal/, sim_host/, codegen/ or tests/ (firmware is the bottom layer);
  - a module folder under firmware/ (other than target/) has no library in needle_firmware, or
    a .cpp file in a module folder is not a source of its module's library.
usage: check_module_links.py --graph <firmware_module_graph.txt> --firmware <repo>/firmware
"""
import argparse
import pathlib
import re
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"', re.MULTILINE)
FORBIDDEN_ROOTS = ("hal", "sim_host", "codegen", "tests")
NOT_MODULES = {"target"}  # firmware/target: images and drivers built on top of all modules
PREFIX = "needle_"


def read_graph(path):
    """Returns {module: {"links": set, "sources": list, "source_dir": Path}}."""
    graph = {}
    current = None
    for line in pathlib.Path(path).read_text().splitlines():
        key, _, value = line.partition(" ")
        if key == "target":
            if not value.startswith(PREFIX):
                raise SystemExit(f"unexpected firmware target name {value}")
            current = graph.setdefault(value[len(PREFIX):], {})
        elif key == "source_dir":
            current["source_dir"] = pathlib.Path(value)
        elif key == "links":
            current["links"] = set(value.split())
        elif key == "sources":
            current["sources"] = value.split()
    return graph


def included_roots(path):
    """Yields (line number, include path) of the quoted includes of one file."""
    text = path.read_text()
    for match in INCLUDE.finditer(text):
        yield text.count("\n", 0, match.start()) + 1, match.group(1)


def check_module(module, entry, modules, firmware, errors):
    folder = firmware / module
    linked = {link[len(PREFIX):] for link in entry["links"]
              if link.startswith(PREFIX) and link[len(PREFIX):] in modules}
    used = set()
    for path in sorted(folder.rglob("*")):
        if path.suffix not in (".hpp", ".cpp", ".h"):
            continue
        shown = path.relative_to(firmware.parent)
        for line, include in included_roots(path):
            parts = include.split("/")
            if parts[0] in FORBIDDEN_ROOTS:
                errors.append(f"{shown}:{line}: firmware includes {include}")
            elif parts[0] == "firmware" and len(parts) > 2 and parts[1] != module:
                used.add(parts[1])
                if parts[1] not in linked:
                    errors.append(f"{shown}:{line}: includes {include}, but {PREFIX}{module} "
                                  f"does not link {PREFIX}{parts[1]}")
    for unused in sorted(linked - used):
        errors.append(f"{PREFIX}{module} links {PREFIX}{unused}, which no file of "
                      f"firmware/{module} includes")
    sources = {(entry["source_dir"] / s).resolve() for s in entry["sources"]}
    for cpp in sorted(folder.rglob("*.cpp")):
        if cpp.resolve() not in sources:
            errors.append(f"{cpp.relative_to(firmware.parent)} is not a source of "
                          f"{PREFIX}{module}")
    for source in sorted(sources):
        if folder.resolve() not in source.parents:
            errors.append(f"{PREFIX}{module} compiles {source}, outside firmware/{module}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--graph", required=True)
    parser.add_argument("--firmware", required=True, type=pathlib.Path)
    args = parser.parse_args()
    graph = read_graph(args.graph)
    errors = []
    folders = {p.name for p in args.firmware.iterdir() if p.is_dir()} - NOT_MODULES
    for missing in sorted(folders - set(graph)):
        errors.append(f"firmware/{missing} has no {PREFIX}{missing} library in needle_firmware")
    for module in sorted(graph):
        check_module(module, graph[module], set(graph), args.firmware, errors)
    for module in sorted(graph):
        links = sorted(l for l in graph[module]["links"] if l[len(PREFIX):] in graph)
        print(f"{PREFIX}{module} -> {' '.join(links) or '(none)'}")
    for error in errors:
        print(f"error: {error}", file=sys.stderr)
    print(f"check_module_links: {len(graph)} modules, {len(errors)} errors")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
