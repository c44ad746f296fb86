"""Helpers the run-table scripts share (learning-table.py, ablation.py,
episodes.py): reading a run's cumulative cost, writing a results table."""
import csv
import json
import os


def cost_after(telemetry, t0):
    """Per agent J_i(T) - J_i(t0), from telemetry.csv's cumulative cost<i> columns."""
    with open(telemetry) as f:
        rows = csv.reader(f)
        header = next(rows)
        cols = [k for k, h in enumerate(header) if h.startswith("cost")]
        at = last = None
        for row in rows:
            vals = [float(row[k]) for k in cols]
            if at is None and float(row[0]) >= t0 - 1e-9:
                at = vals
            last = vals
    if at is None:
        raise ValueError(f"{telemetry} ends before t = {t0}")
    return [b - a for a, b in zip(at, last)]


def write_results(out, name, data, lines):
    """DIR/NAME.json and DIR/NAME.md (the table), printed too."""
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, f"{name}.json"), "w") as f:
        json.dump(data, f, indent=2)
    md = "\n".join(lines) + "\n"
    with open(os.path.join(out, f"{name}.md"), "w") as f:
        f.write(md)
    print(md)
    print(f"results: {out}/{name}.json, {out}/{name}.md")
