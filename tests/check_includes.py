#!/usr/bin/env python3
"""The include rule of docs/architecture.md: layers point one way.

Every #include "..." of a Kairos source is classified by what it names:

  core      kairos/<name>.hpp        common/include (scenario, graph, telemetry, cost, deadline, summary, ...)
  security  kairos/security/...      common/security
  dds       kairos/dds/...           common/dds (messages, links, the step protocol, the participant)
  idl       kairos.h, kairos*Types.h the generated IDL types
  agent, plant, leader, attacker, sim   kairos/<layer>/...

and each folder may include only the layers below it. Exit 1 with one line
per include that points up (file:line: what, and what that folder may use).

Usage: check_includes.py [--root DIR]
"""
import argparse
import pathlib
import re
import sys

# What each folder may include. A process (*_main.cpp, *_process.{hpp,cpp})
# and the files named in ADAPTERS also reach the transport; the rest of a
# domain library must not.
RULES = [
    ("common/security", {"core", "security"}),
    ("common/dds", {"core", "security", "dds", "idl"}),
    ("common", {"core"}),
    ("agent", {"core", "agent"}),
    ("plant", {"core", "plant"}),
    ("leader", {"core", "leader"}),
    ("attacker", {"core", "leader", "attacker"}),
    ("sim", {"core", "dds", "idl", "agent", "plant", "leader", "attacker", "sim"}),
    ("tools", {"core", "security", "dds", "idl", "agent", "plant", "leader", "attacker", "sim", "tools"}),
]
TRANSPORT = {"dds", "idl", "security"}
ADAPTERS = {"agent/include/kairos/agent/command_message.hpp", "agent/src/command_message.cpp"}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def layer_of(header: str):
    if header in ("kairos.h",) or re.fullmatch(r"kairos\w*(PubSubTypes|TypeObject)\.h", header):
        return "idl"
    m = re.fullmatch(r"kairos/(\w+)/.+", header)
    if m:
        return m.group(1)
    if re.fullmatch(r"kairos/[\w.]+", header):
        return "core"
    return None  # a folder-local header (tools/emit.hpp) or a third-party one


def allowed_for(rel: str):
    for prefix, allowed in RULES:
        if rel == prefix or rel.startswith(prefix + "/"):
            process = re.search(r"_(main|process)\.(cpp|hpp)$", rel) is not None
            extra = TRANSPORT if process or rel in ADAPTERS else set()
            return prefix, allowed | extra
    return None, None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", default=str(pathlib.Path(__file__).resolve().parent.parent))
    args = ap.parse_args()
    root = pathlib.Path(args.root)
    bad, checked = [], 0
    for path in sorted(root.rglob("*")):
        if path.suffix not in (".hpp", ".cpp", ".h") or not path.is_file():
            continue
        rel = path.relative_to(root).as_posix()
        if rel.startswith(("build", ".")) or "/build" in rel:
            continue
        prefix, allowed = allowed_for(rel)
        if prefix is None:
            continue  # tests, bench, the generated IDL code
        checked += 1
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            layer = layer_of(m.group(1))
            if layer is not None and layer not in allowed:
                bad.append(f"{rel}:{n}: includes \"{m.group(1)}\" ({layer}); {prefix}/ may include only: "
                           + ", ".join(sorted(allowed)))
    for b in bad:
        print(b)
    if checked == 0:
        print(f"check_includes: no sources under {root}", file=sys.stderr)
        return 2
    print(f"check_includes: {checked} files, {len(bad)} include(s) pointing up")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
