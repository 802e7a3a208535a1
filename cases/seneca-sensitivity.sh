#!/usr/bin/env bash
# What moves the jet touchdown time of Seneca Lake shot 1: runs variants of cases/seneca-shot1.toml
# through `bubblefsi run` and prints a table.
# Usage: bash cases/seneca-sensitivity.sh   (from the repository root; about a minute)
set -euo pipefail
source "$(dirname "$0")/sweep-lib.sh"
base=cases/seneca-shot1.toml
echo "| variant | jet touchdown (ms) | change vs base | jet speed (m/s) |"
echo "|---|---|---|---|"
t_base=""
variant() { # label sed-expression extra-toml
  local f="$work/case.toml" out="$work/out"
  sed "$2" "$base" > "$f"
  printf "%b" "${3:-}" >> "$f"
  rm -rf "$out"
  "$bin" run "$f" --out "$out" --quiet > /dev/null 2>&1 || true
  python3 - "$out/summary.json" "$1" "$t_base" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); b = s["bubble"]; label = sys.argv[2]; base = sys.argv[3]
t = b["jet_impact_time_s"]
if t is None:
    print(f"| {label} | no touchdown ({s['stop_reason'] or s['error']}) | | |"); sys.exit()
t *= 1e3
change = f"{100 * (t / float(base) - 1):+.1f} %" if base else "(base)"
print(f"| {label} | {t:.2f} | {change} | {b['jet_velocity_m_s']:.0f} |")
PY
}
variant "base: CH-6 by similitude, k = 1.25, 24 bubble segments, 40 plate segments" 's/x/x/'
t_base=$(python3 -c "import json;print(1e3*json.load(open('$work/out/summary.json'))['bubble']['jet_impact_time_s'])")
variant "k = 1.4 (recalibrated to the same R_max and period)" 's/polytropic_index = 1.25/polytropic_index = 1.4/'
variant "no gravity" 's/gravity_m_s2 = 9.81/gravity_m_s2 = 0.0/'
variant "32 bubble segments" 's/x/x/' '[numerics]\nbubble_segments = 32\n'
variant "60 plate segments per face" 's/^segments = 40/segments = 60/'
variant "standoff 0.65 R_max" 's/center_m = \[0.0, 0.0, 0.154432\]/center_m = [0.0, 0.0, 0.135526]/; s/at_m = \[0.0, 0.141732\]/at_m = [0.0, 0.122826]/'
variant "standoff 0.85 R_max" 's/center_m = \[0.0, 0.0, 0.154432\]/center_m = [0.0, 0.0, 0.173329]/; s/at_m = \[0.0, 0.141732\]/at_m = [0.0, 0.160616]/'
variant "plate radius halved (17.5 in)" 's/radius_m = 0.889 /radius_m = 0.4445 /'
variant "plate radius doubled (70 in)" 's/radius_m = 0.889 /radius_m = 1.778 /'
variant "P_g0 = 100 P_o, R0 = 0.1485 R_max (not calibrated: period 1.989 T)" 's/^\[bubble.charge\]//; s/^explosive = "CH-6"//; s/^mass_kg = 0.0103//; s/^depth_m = 50.749.*//; s/polytropic_index = 1.25/polytropic_index = 1.25\ninitial_radius_m = 0.028062\ninitial_gas_pressure_pa = 5.96929e7/'
echo
echo "Measured (and computed in the seed paper): 15.5 ms."
