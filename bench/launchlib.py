"""What the bench scripts that run kairos-launch share."""
import json
import os
import subprocess


def launch(cmd, run_dir, timeout):
    """Runs a kairos-launch command line; (exit code or "timeout", the run's
    summary.json as a dict, {} when there is none)."""
    try:
        code = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout).returncode
    except subprocess.TimeoutExpired:
        code = "timeout"
    try:
        with open(os.path.join(run_dir, "summary.json")) as f:
            return code, json.load(f)
    except (OSError, ValueError):
        return code, {}
