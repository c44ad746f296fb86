#!/usr/bin/env python3
"""Mutation testing: plants each small bug of mutations.txt into a scratch
copy of the working tree, rebuilds the unit tests there, runs them, and
reports which mutations the tests kill. A tool to run before a stop (it
rebuilds, about a minute a mutation on 2 cores), not part of CI.

    python3 tests/mutation/run.py [--only 1,5] [--keep DIR] [--jobs N]

Exit status 0 when every mutation is killed, 1 when one survives or does
not apply, 2 on bad arguments. The table goes to stdout and, as Markdown,
to <scratch>/mutations.md.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def parse(path):
    muts, cur = [], None
    for raw in open(path):
        line = raw.rstrip("\n")
        if line.startswith("#") or not line.strip():
            continue
        if line.startswith("== "):
            name, file, test = [x.strip() for x in line[3:].split("|")]
            cur = {"name": name, "file": file, "test": test, "find": [], "replace": []}
            muts.append(cur)
        elif line.startswith("- ") and cur is not None:
            cur["find"].append(line[2:])
        elif line.startswith("+ ") and cur is not None:
            cur["replace"].append(line[2:])
        else:
            sys.exit(f"mutation: {path}: cannot read the line {line!r}")
    return muts


def run(cmd, cwd, timeout):
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--only", help="comma-separated mutation numbers (1-based)")
    p.add_argument("--keep", help="use (and keep) this scratch directory")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    a = p.parse_args()
    muts = parse(os.path.join(HERE, "mutations.txt"))
    pick = range(1, len(muts) + 1)
    if a.only:
        try:
            pick = [int(x) for x in a.only.split(",")]
        except ValueError:
            print("mutation: --only takes numbers, e.g. 1,5", file=sys.stderr)
            return 2
    scratch = a.keep or tempfile.mkdtemp(prefix="kairos-mutation-")
    src = os.path.join(scratch, "src")
    build = os.path.join(scratch, "build")
    # The working tree as it is (tracked and untracked, not ignored), not the build.
    files = run(["git", "ls-files", "-co", "--exclude-standard"], ROOT, 60).stdout.split("\n")
    for f in files:
        if not f or not os.path.isfile(os.path.join(ROOT, f)):
            continue
        dst = os.path.join(src, f)
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        with open(os.path.join(ROOT, f), "rb") as fh:
            data = fh.read()
        # Write only what differs, with a fresh time stamp: a kept scratch build
        # must see every change (copying the old time stamps would hide one
        # behind an object file built from a mutation).
        if not os.path.exists(dst) or open(dst, "rb").read() != data:
            with open(dst, "wb") as fh:
                fh.write(data)
            shutil.copymode(os.path.join(ROOT, f), dst)
    print(f"mutation: scratch copy in {scratch}", flush=True)
    r = run(["cmake", "-S", src, "-B", build, "-DCMAKE_BUILD_TYPE=Release"], scratch, 600)
    if r.returncode != 0:
        sys.exit("mutation: cmake failed:\n" + r.stderr[-3000:])
    unit = os.path.join(build, "bin", "kairos_unit_tests")

    def rebuild(target):
        return run(["cmake", "--build", build, "-j", str(a.jobs)] + (["--target", target] if target else []), scratch, 3600)

    r = rebuild("kairos_unit_tests")
    if r.returncode != 0:
        sys.exit("mutation: the unmutated tree does not build:\n" + r.stdout[-3000:])
    r = run([unit, "--gtest_brief=1"], scratch, 1800)
    if r.returncode != 0:
        sys.exit("mutation: the unit tests fail before any mutation:\n" + r.stdout[-3000:])
    rows = []
    for n in pick:
        if n < 1 or n > len(muts):
            print(f"mutation: no mutation {n}", file=sys.stderr)
            return 2
        m = muts[n - 1]
        path = os.path.join(src, m["file"])
        original = open(path).read()
        find, repl = "\n".join(m["find"]), "\n".join(m["replace"])
        t0 = time.time()
        if original.count(find) != 1:
            rows.append((n, m, "NOT APPLIED", f"the text occurs {original.count(find)} times in {m['file']}", 0))
            print(f"[{n}] {m['name']}: NOT APPLIED", flush=True)
            continue
        with open(path, "w") as f:
            f.write(original.replace(find, repl))
        try:
            ctest = m["test"].startswith("ctest:")
            b = rebuild(None if ctest else "kairos_unit_tests")
            if b.returncode != 0:
                verdict, detail = "DOES NOT BUILD", (b.stdout + b.stderr)[-300:].strip().replace("\n", " ")
            elif ctest:
                t = run(["ctest", "--test-dir", build, "-R", m["test"][6:], "--timeout", "600"], scratch, 3600)
                verdict = "killed" if t.returncode != 0 else "SURVIVED"
                detail = m["test"]
            else:
                filt = [] if m["test"] == "*" else [f"--gtest_filter={m['test']}"]
                t = run([unit, "--gtest_brief=1"] + filt, scratch, 1800)
                failed = sorted(set(re.findall(r"\[  FAILED  \] ([\w/.]+)", t.stdout)))
                verdict = "killed" if t.returncode != 0 else "SURVIVED"
                detail = ", ".join(failed[:3]) + (f" (+{len(failed) - 3})" if len(failed) > 3 else "")
        finally:
            with open(path, "w") as f:
                f.write(original)
        rows.append((n, m, verdict, detail, time.time() - t0))
        print(f"[{n}] {m['name']}: {verdict} {detail}", flush=True)
    lines = ["| # | mutation | file | verdict | killed by |", "|---|---|---|---|---|"]
    for n, m, verdict, detail, _ in rows:
        lines.append(f"| {n} | {m['name']} | {m['file']} | {verdict} | {detail} |")
    md = "\n".join(lines) + "\n"
    with open(os.path.join(scratch, "mutations.md"), "w") as f:
        f.write(md)
    print(md)
    killed = sum(1 for r in rows if r[2] == "killed")
    print(f"{killed} of {len(rows)} mutations killed; table in {scratch}/mutations.md")
    if not a.keep:
        shutil.rmtree(build, ignore_errors=True)
    return 0 if killed == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
