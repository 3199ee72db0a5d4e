#!/usr/bin/env bash
# Mechanical-model frequency responses (tld mech, 3 odd modes) for every Table 2.1 configuration and amplitude.
set -eu
cd "$(dirname "$0")/../.."
TLD=${TLD:-target/release/tld}
m() { # scene x0/L L
  local x0=$(python3 -c "print($2*$3)")
  "$TLD" mech docs/atlas/scenes/$1.toml --x0 "$x0" --beta 0.8:1.2:81 --modes 3 --out docs/atlas/mech/$1_X$(python3 -c "print(f'{$2:.4f}'[2:])") > /dev/null
}
m love2010_L1524_hL0183 0.005 1.524
for a in 0.005 0.016 0.031; do m t3_hL0123 $a 0.966; done
for a in 0.0026 0.0052 0.0104 0.0207; do m love2013_hL0050 $a 0.966; m love2013_hL0100 $a 0.966; done
for a in 0.0026 0.0052 0.0104; do m love2013_hL0150 $a 0.966; m love2013_hL0200 $a 0.966; done
for a in 0.0026 0.0052; do m love2013_hL0250 $a 0.966; done
