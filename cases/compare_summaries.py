"""Compares the summary.json numbers of two sets of runs, case by case.

    python3 cases/compare_summaries.py BEFORE_DIR AFTER_DIR [--tolerance 1e-12]

BEFORE_DIR and AFTER_DIR each hold one run directory per case (as `bubblefsi run CASE --out
DIR/<case>` writes them). Every number of each summary.json is compared, relative to the larger
magnitude of the pair, except the wall-clock times (`run.wall_s`, `run.fluid_s`,
`run.structure_s`, `run.exchange_s`, `run.structure_round_trip_s`), which no two runs share.
Prints one line per case (the largest relative difference and where it is) and exits 1 when a
case differs by more than the tolerance, is missing on one side, or changed status.
"""
import json
import os
import sys

TIMES = {"wall_s", "fluid_s", "structure_s", "exchange_s", "structure_round_trip_s"}


def leaves(value, path=""):
    """(path, value) of every leaf of a JSON value."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from leaves(v, f"{path}[{i}]")
    else:
        yield path, value


def compare(a, b):
    """The largest relative difference between two summaries and its path (inf for a
    difference in kind: a number against a null, a text against another)."""
    la, lb = dict(leaves(a)), dict(leaves(b))
    worst, where = 0.0, ""
    for path in sorted(set(la) | set(lb)):
        if path.split(".")[-1] in TIMES:
            continue
        x, y = la.get(path), lb.get(path)
        if isinstance(x, (int, float)) and isinstance(y, (int, float)) and not isinstance(x, bool):
            scale = max(abs(x), abs(y))
            d = abs(x - y) / scale if scale > 0 else 0.0
        else:
            d = 0.0 if x == y else float("inf")
        if d > worst:
            worst, where = d, path
    return worst, where


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    tol = 1e-12
    if "--tolerance" in argv:
        tol = float(argv[argv.index("--tolerance") + 1])
        args.remove(argv[argv.index("--tolerance") + 1])
    if len(args) != 2:
        sys.exit(__doc__)
    before, after = args
    failed = False
    for case in sorted(set(os.listdir(before)) | set(os.listdir(after))):
        pa, pb = (os.path.join(d, case, "summary.json") for d in (before, after))
        if not (os.path.exists(pa) and os.path.exists(pb)):
            print(f"{case:40s} missing on one side")
            failed = True
            continue
        a, b = json.load(open(pa)), json.load(open(pb))
        worst, where = compare(a, b)
        ok = worst <= tol
        failed |= not ok
        print(f"{case:40s} {a['status']:>9s} {worst:9.2e} {where if worst else ''}")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main(sys.argv[1:])
