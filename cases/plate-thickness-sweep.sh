#!/usr/bin/env bash
# The seed paper's Figure 3b against the plate's first wet period (cases/README.md, "The deforming
# plate against the seed paper"): runs cases/plate-steel-resonant.toml (both faces wetted, clamped
# at R_f = 2.5 R_max, no damping) with steel plates of 12 to 20 mm through `bubblefsi run
# --structure in-process`, takes each plate's first wet period from `bubblefsi modes`, and prints,
# for the plate's centre, its turning points, its largest displacement away from the bubble and
# whether the run shows the whole of Figure 3b: pushed away first, moving toward the bubble at its
# maximum volume, pushed away again in the collapse, the largest displacement away from the bubble
# in the last tenth of the time to touchdown.
# Usage: bash cases/plate-thickness-sweep.sh   (from the repository root; about 6 minutes)
set -euo pipefail
source "$(dirname "$0")/sweep-lib.sh"
base=cases/plate-steel-resonant.toml
thicknesses_mm=(12 13 14 15 16 18 20)
# case H_MM: the case with a steel plate H_MM thick, its bottom face where it was
case_for() {
  local h z
  h=$(python3 -c "print($1 / 1000)")
  z=$(python3 -c "print(f'{0.1416037 + $1 / 2000:.7f}')")
  sed -e "s/^thickness_m = 0.014 /thickness_m = $h /" \
      -e "s/^center_m = \[0.0, 0.0, 0.1486037\]/center_m = [0.0, 0.0, $z]/" "$base" > "$work/h$1.toml"
  if ! grep -q "^thickness_m = $h " "$work/h$1.toml" || ! grep -q "^center_m = \[0.0, 0.0, $z\]" "$work/h$1.toml"; then
    echo "error: no 'thickness_m = 0.014' or plate 'center_m' line in $base" >&2; exit 1
  fi
}
for h in "${thicknesses_mm[@]}"; do
  case_for "$h"
  "$bin" modes "$work/h$h.toml" --out "$work/modes-$h" --count 1 > /dev/null 2>&1
done
# two runs at a time (a failed run leaves its summary.json naming the error)
for ((i = 0; i < ${#thicknesses_mm[@]}; i += 2)); do
  for h in "${thicknesses_mm[@]:i:2}"; do
    "$bin" run "$work/h$h.toml" --out "$work/run-$h" --structure in-process --quiet > /dev/null 2>&1 &
  done
  wait || true
done
python3 - "$work" "${thicknesses_mm[@]}" <<'PY'
import csv, json, sys
work, hs = sys.argv[1], sys.argv[2:]


def reversals(u):
    """Indices where u turns back by more than 5 % of its range (smaller wiggles are ringing,
    as in the run's displacements.md)."""
    threshold = 0.05 * (max(u) - min(u))
    out, direction, ext = [], 0, 0
    for i in range(1, len(u)):
        if direction == 0:
            if abs(u[i] - u[0]) > threshold:
                direction, ext = (1 if u[i] > u[0] else -1), i
        elif direction * (u[i] - u[ext]) > 0:
            ext = i
        elif direction * (u[ext] - u[i]) > threshold:
            out.append(ext)
            direction, ext = -direction, i
    return out


print("| steel plate | first wet period / bubble period | turning points of the centre (ms: mm) | largest away from the bubble | touchdown | Figure 3b |")
print("|---|---|---|---|---|---|")
for h in hs:
    mode = next(csv.DictReader(open(f"{work}/modes-{h}/modes.csv")))
    ratio = float(mode["wet_period_over_bubble_period"])
    s = json.load(open(f"{work}/run-{h}/summary.json"))
    rows = list(csv.DictReader(open(f"{work}/run-{h}/history.csv")))
    t = [float(r["t_s"]) for r in rows]
    uz = [float(r["uz_plate-centre_m"]) for r in rows]
    vol = [float(r["volume_m3"]) for r in rows]
    turns = reversals(uz)
    points = ", ".join(f"{1e3 * t[i]:.1f}: {1e3 * uz[i]:+.1f}" for i in turns)
    i_away = max(range(len(uz)), key=lambda i: uz[i])
    if s["status"] != "completed":
        end = f"failed at {1e3 * t[-1]:.1f} ms"
        shows = "no (run failed)"
    else:
        end = f"{1e3 * t[-1]:.2f} ms, {1e3 * uz[-1]:+.1f} mm"
        i_max = vol.index(max(vol))
        first_away = uz[1] > 0
        toward_at_max = uz[i_max + 1] < uz[i_max]
        away_again = any(i > i_max and uz[i] < uz[i - 1] for i in turns)
        late = t[i_away] >= 0.9 * t[-1]
        shows = "yes" if first_away and toward_at_max and away_again and late else "no"
    print(f"| {h} mm | {ratio:.2f} | {points} | {1e3 * uz[i_away]:+.1f} mm at {1e3 * t[i_away]:.1f} ms | {end} | {shows} |")
PY
