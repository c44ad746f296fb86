#!/usr/bin/env python3
"""Size limits of docs/architecture.md: an executable's *_main.cpp (agent/,
plant/, leader/, attacker/, sim/, tools/) stays short
(its work lives in the parts it wires together) and no function in agent/,
plant/, leader/, attacker/ or tools/ grows past a screenful.

  --main-lines N       longest *_main.cpp (default 150)
  --function-lines N   longest function body, braces included (default 80)

A function is found by a heuristic that fits this code base's style: a line
at namespace or class level that opens a brace after a parameter list and is
not a control statement, a type or a namespace; its length runs to the
matching brace (lambdas inside count toward it). Exit 1 listing every file or
function over its limit.
"""
import argparse
import pathlib
import re
import sys

FOLDERS = ("agent", "plant", "leader", "attacker", "tools")  # function sizes
MAIN_FOLDERS = FOLDERS + ("sim",)                            # *_main.cpp sizes
NOT_A_FUNCTION = re.compile(r"^\s*(if|for|while|switch|else|do|try|catch|namespace|class|struct|enum|union|return)\b|=\s*\[|^\s*\[")


def strip(line: str) -> str:
    line = re.sub(r'"(\\.|[^"\\])*"', '""', line)
    line = re.sub(r"'(\\.|[^'\\])+'", "''", line)
    return line.split("//", 1)[0]


def functions(text: str):
    """(name, first line, length) of every top-level function body."""
    lines = [strip(l) for l in text.splitlines()]
    depth = 0          # brace depth
    scopes = []        # per open brace: 'scope' (namespace/class) or 'function' or 'block'
    current = None     # (name, start line, depth at open)
    header = ""
    out = []
    for n, line in enumerate(lines, 1):
        if current is None:
            header = (header + " " + line).strip() if not line.strip().startswith("#") else ""
        for ch in line:
            if ch == "{":
                in_scope = all(s == "scope" for s in scopes)
                if current is None and in_scope:
                    h = header.split(";")[-1]
                    if re.search(r"\)\s*(const)?\s*(noexcept)?\s*(override|final)?\s*(->\s*[\w:<>,\s*&]+)?\s*(:.*)?\{?$", h.rstrip("{ ").rstrip() + "{") \
                            and "(" in h and not NOT_A_FUNCTION.search(h):
                        name = re.findall(r"([~\w:]+)\s*\(", h)
                        current = (name[0] if name else "?", n, depth)
                        scopes.append("function")
                    else:
                        scopes.append("scope")
                else:
                    scopes.append("block")
                depth += 1
                header = ""
            elif ch == "}":
                depth -= 1
                kind = scopes.pop() if scopes else "scope"
                if kind == "function" and current is not None and depth == current[2]:
                    out.append((current[0], current[1], n - current[1] + 1))
                    current = None
                header = ""
            elif ch == ";" and current is None:
                header = ""
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", default=str(pathlib.Path(__file__).resolve().parent.parent))
    ap.add_argument("--main-lines", type=int, default=150)
    ap.add_argument("--function-lines", type=int, default=80)
    args = ap.parse_args()
    root = pathlib.Path(args.root)
    bad, counted = [], 0
    for folder in MAIN_FOLDERS:
        for path in sorted((root / folder).rglob("*.cpp")):
            rel = path.relative_to(root).as_posix()
            text = path.read_text(errors="replace")
            if rel.endswith("_main.cpp") and len(text.splitlines()) > args.main_lines:
                bad.append(f"{rel}: {len(text.splitlines())} lines (a *_main.cpp may have {args.main_lines})")
            if folder not in FOLDERS:
                continue
            for name, start, length in functions(text):
                counted += 1
                if length > args.function_lines:
                    bad.append(f"{rel}:{start}: {name} is {length} lines (a function may have {args.function_lines})")
    for b in bad:
        print(b)
    if counted == 0:
        print("check_sizes: no functions found", file=sys.stderr)
        return 2
    print(f"check_sizes: {counted} functions in {', '.join(FOLDERS)}; {len(bad)} over their limit")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
