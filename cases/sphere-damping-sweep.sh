#!/usr/bin/env bash
# The order of the bubble periods next to the moving and the flexible sphere against the shell's
# structural damping (cases/README.md, "The spheres against the seed paper"): runs
# cases/sphere-1.5-flexible.toml through `bubblefsi run --structure in-process` with
# stiffness-proportional Rayleigh damping (`rayleigh_beta_s`) set to a fraction zeta of critical at
# the shell's n = 3 wet mode (the mode `bubblefsi modes` lists with the wet shape `n = 3`), and
# prints the period (first volume minimum) and the peak overpressure at the sphere's top against the
# fixed sphere's, with the moving sphere's for comparison.
# Usage: bash cases/sphere-damping-sweep.sh   (from the repository root; about a minute)
set -euo pipefail
source "$(dirname "$0")/sweep-lib.sh"
"$bin" modes cases/sphere-1.5-flexible.toml --count 4 --out "$work/modes" > /dev/null
f3=$(python3 -c "import csv, sys; print(next(r['wet_hz'] for r in csv.DictReader(open(sys.argv[1])) if r['wet_shape'] == 'n = 3'))" "$work/modes/modes.csv")
run() { # CASE OUT [BETA]: the case, with rayleigh_beta_s = BETA in [body.structure] if given
  local f="$work/case.toml"
  if [ -n "${3:-}" ]; then
    sed "s/^\[body.structure\]/[body.structure]\nrayleigh_beta_s = $3/" "$1" > "$f"
  else
    cp "$1" "$f"
  fi
  "$bin" run "$f" --out "$2" --structure in-process --quiet > /dev/null 2>&1 || true
}
run cases/sphere-1.5-fixed.toml "$work/fixed"
run cases/sphere-1.5-moving.toml "$work/moving"
zetas=(0 0.01 0.02 0.03 0.05 0.10 0.20)
for z in "${zetas[@]}"; do
  beta=$(python3 -c "import math; print(2 * $z / (2 * math.pi * $f3))")
  run cases/sphere-1.5-flexible.toml "$work/flexible-$z" "$beta"
done
python3 - "$work" "$f3" "${zetas[@]}" <<'PY'
import math, sys
work, f3, zetas = sys.argv[1], float(sys.argv[2]), sys.argv[3:]
sys.path.insert(0, "cases")
from sweep_summary import period_and_peak
load = lambda name: period_and_peak(f"{work}/{name}")
t_fixed, p_fixed = load("fixed")
t_moving, p_moving = load("moving")
pct = lambda x, ref: f"{100 * (x / ref - 1):+.2f} %"
print(f"fixed sphere: period {1e3 * t_fixed:.4f} ms, peak overpressure at its top {p_fixed / 1e6:.3f} MPa;")
print(f"moving sphere: period {pct(t_moving, t_fixed)}, peak overpressure {pct(p_moving, p_fixed)};")
print(f"the flexible shell's n = 3 wet mode: {f3:.2f} Hz")
print()
print("| zeta at n = 3 | rayleigh_beta_s (s) | flexible: period | flexible: peak overpressure | order of the periods |")
print("|---|---|---|---|---|")
for z in zetas:
    t, p = load(f"flexible-{z}")
    beta = 2 * float(z) / (2 * math.pi * f3)
    order = "fixed > moving > flexible (the paper's)" if t < t_moving else "fixed > flexible > moving"
    print(f"| {100 * float(z):g} % | {beta:.3e} | {pct(t, t_fixed)} | {pct(p, p_fixed)} | {order} |")
PY
