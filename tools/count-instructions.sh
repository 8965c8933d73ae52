#!/usr/bin/env bash
# Instructions per fluid particle and step of the rate evaluation (the pair sweeps and
# what the evaluation does around them), counted by callgrind on the benchmark dam break:
# the same on every run, so a change to the solver's work shows even on a host whose
# speed drifts (docs/performance.md, "tools/count-instructions.sh").
#
#   tools/count-instructions.sh [SCHEME ...]     default: classical rdivu
#   END_TIME=0.0005 tools/count-instructions.sh rdivu
#
# The counted binary is the ordinary release build, on its `avx2+fma` arithmetic path
# (`rdsph::arch`; `RDSPH_SIMD=portable` counts the portable one), which has no AVX-512
# instruction (valgrind 3.19 cannot decode them). Its results are bitwise those of every
# path.
# Each scheme takes about 90 s under valgrind at the default end time.
set -euo pipefail
cd "$(dirname "$0")/.."
for tool in valgrind callgrind_annotate; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "count-instructions: $tool not found (Debian/Ubuntu: apt install valgrind)" >&2
    exit 2
  fi
done
schemes=("$@")
[ ${#schemes[@]} -eq 0 ] && schemes=(classical rdivu)
end=${END_TIME:-0.0002}
cargo build --release -p rdsph-cli --quiet
bin=target/release/rdsph
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '%-10s %8s %6s %16s %22s\n' scheme particles steps instructions "per particle-step"
for scheme in "${schemes[@]}"; do
  RDSPH_SIMD=${RDSPH_SIMD:-avx2+fma} valgrind --tool=callgrind --callgrind-out-file="$tmp/$scheme.cg" --log-file="$tmp/$scheme.vg" "$bin" run \
    cases/bench_dambreak.toml --threads 1 --set end_time="$end" --scheme "$scheme" \
    --out "$tmp/$scheme" --quiet >"$tmp/$scheme.log" 2>&1 || {
    echo "count-instructions: the $scheme run failed:" >&2
    tail -5 "$tmp/$scheme.log" >&2
    exit 1
  }
  # fluid particles: column `particles` of run.csv's first row
  particles=$(awk -F, 'NR == 1 { for (k = 1; k <= NF; k++) if ($k == "particles") c = k }
                       NR == 2 { print $c }' "$tmp/$scheme/run.csv")
  # the rate evaluations of the time loop: "evaluate (Nx)" called from Simulation::run
  # (the initial one, called from Simulation::new, is left out)
  read -r instr steps < <(callgrind_annotate --tree=calling --inclusive=yes "$tmp/$scheme.cg" |
    awk '/^ *[0-9,]+ .*\*  .*Simulation<_,K>::run \[/ { inrun = 1; next }
         inrun && /\*  / { inrun = 0 }
         inrun && /Simulation<_,K>::evaluate \([0-9]+x\)/ {
           n = $1; gsub(",", "", n); x = $0; sub(/.*evaluate \(/, "", x); sub(/x\).*/, "", x)
           print n, x; exit }') || true
  if [ -z "${instr:-}" ] || [ -z "$particles" ]; then
    echo "count-instructions: could not read the counts of the $scheme run" >&2
    exit 1
  fi
  awk -v s="$scheme" -v p="$particles" -v n="$steps" -v i="$instr" \
    'BEGIN { printf "%-10s %8d %6d %16.0f %22.0f\n", s, p, n, i, i / (p * n) }'
done
