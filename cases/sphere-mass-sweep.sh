#!/usr/bin/env bash
# The order of the bubble periods next to the moving and the flexible sphere against the sphere's
# mass (cases/README.md, "The spheres against the seed paper"): runs
# cases/sphere-1.5-{fixed,moving,flexible}.toml through `bubblefsi run --structure in-process` with
# only `mass_kg` scaled (the same for the moving and the flexible sphere) and prints the period
# (first volume minimum) and the peak overpressure at the sphere's top against the fixed sphere's,
# as a table.
# Usage: bash cases/sphere-mass-sweep.sh   (from the repository root; a few minutes)
set -euo pipefail
source "$(dirname "$0")/sweep-lib.sh"
# run CASE MASS_KG OUT: the case with its mass_kg line set to MASS_KG (none: unchanged)
run() {
  local f="$work/case.toml"
  if [ "$2" = none ]; then cp "$1" "$f"; else sed "s/^mass_kg = 82251.0 /mass_kg = $2 /" "$1" > "$f"; fi
  if [ "$2" != none ] && ! grep -q "^mass_kg = $2 " "$f"; then
    echo "error: no 'mass_kg = 82251.0' line in $1" >&2; exit 1
  fi
  "$bin" run "$f" --out "$3" --structure in-process --quiet > /dev/null 2>&1 || true
}
run cases/sphere-1.5-fixed.toml none "$work/fixed"
ratios=(225 169 112 56 28)
for ratio in "${ratios[@]}"; do
  mass=$(python3 -c "print(82251.0 * $ratio / 225)")
  run cases/sphere-1.5-moving.toml "$mass" "$work/moving-$ratio"
  run cases/sphere-1.5-flexible.toml "$mass" "$work/flexible-$ratio"
done
python3 - "$work" "${ratios[@]}" <<'PY'
import sys
work, ratios = sys.argv[1], sys.argv[2:]
sys.path.insert(0, "cases")
from sweep_summary import period_and_peak
load = lambda name: period_and_peak(f"{work}/{name}")
t_fixed, p_fixed = load("fixed")
print(f"fixed sphere: period {1e3 * t_fixed:.4f} ms, peak overpressure at its top {p_fixed / 1e6:.3f} MPa")
print()
print("| mass (times the bubble's displaced water) | " + " | ".join(ratios) + " |")
print("|---|" + "---|" * len(ratios))
cols = {r: (load(f"moving-{r}"), load(f"flexible-{r}")) for r in ratios}
pct = lambda x, ref: f"{100 * (x / ref - 1):+.2f} %"
print("| moving: period | " + " | ".join(pct(cols[r][0][0], t_fixed) for r in ratios) + " |")
print("| flexible: period | " + " | ".join(pct(cols[r][1][0], t_fixed) for r in ratios) + " |")
print("| moving: peak overpressure | " + " | ".join(pct(cols[r][0][1], p_fixed) for r in ratios) + " |")
print("| flexible: peak overpressure | " + " | ".join(pct(cols[r][1][1], p_fixed) for r in ratios) + " |")
PY
