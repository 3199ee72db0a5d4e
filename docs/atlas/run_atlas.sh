#!/usr/bin/env bash
# Frequency-response atlas (docs/atlas.md): one SPH sweep per Table 2.1 depth/tank, draft preset
# (dp = 0.01 m, dt = 1e-3 s); the mechanical model beside it. T3 ran with 7 frequencies 0.85..1.15 x 30 s;
# the others (to keep them affordable) with 5 frequencies 0.9..1.1 x 25 s: BETA=0.9:1.1:5 DUR=25.
# love2013_hL0200/0250 and love2010_L1524 ran later on an idle machine with 7 x 30 s (the defaults):
#   bash docs/atlas/run_atlas.sh love2013_hL0200_X0052 love2013_hL0250_X0052 love2010_L1524_hL0183_X0050
# Usage: bash docs/atlas/run_atlas.sh [NAME...]  (from the repository root; binary: target/release/tld;
# no names = all seven)
set -u
cd "$(dirname "$0")/../.."
TLD=${TLD:-target/release/tld}
BETA=${BETA:-0.85:1.15:7}
DUR=${DUR:-30}
ONLY=" $* "
run() { # name x0/L L
  local name=$1 x0l=$2 l=$3
  [ "$ONLY" = "  " ] || [[ "$ONLY" == *" $name "* ]] || return 0
  local x0=$(python3 -c "print($x0l*$l)")
  local out=docs/atlas/$name
  mkdir -p "$out"
  local t0=$(date +%s)
  "$TLD" sweep docs/atlas/scenes/${name%_X*}.toml --x0 "$x0" --beta "$BETA" --duration "$DUR" --out "$out" > "$out/log.txt" 2>&1
  local rc=$?
  echo "$name x0/L=$x0l beta=$BETA duration=$DUR rc=$rc wall=$(( $(date +%s) - t0 )) s" | tee -a docs/atlas/runs.txt
}
[ -n "${SKIP_T3:-}" ] || run t3_hL0123_X0050 0.005 0.966
run love2013_hL0100_X0052 0.0052 0.966
run love2013_hL0150_X0052 0.0052 0.966
run love2013_hL0050_X0052 0.0052 0.966
run love2013_hL0200_X0052 0.0052 0.966
run love2013_hL0250_X0052 0.0052 0.966
run love2010_L1524_hL0183_X0050 0.005 1.524
