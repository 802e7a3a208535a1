"""What the case scripts read from a run directory (imported by their table printers)."""
import json
import sys


def period_and_peak(run_dir, probe="sphere-top"):
    """The period (first volume minimum, s) and the probe's peak overpressure (Pa) of a
    completed run; exits naming the run's error otherwise."""
    s = json.load(open(f"{run_dir}/summary.json"))
    if s["status"] != "completed":
        sys.exit(f"{run_dir}: {s['error']}")
    return s["bubble"]["time_of_min_volume_s"], s["probes"][probe]["peak_overpressure_pa"]
