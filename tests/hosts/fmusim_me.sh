#!/usr/bin/env bash
# DrivelineClunk in Model Exchange under the Reference-FMUs' fmusim (built by hand,
# docs/fmu.md): tip-in and tip-out B at fmusim's default tolerance, 1e-6 and 1e-8,
# output intervals 1e-3 and 1e-5; prints each run's last row (time, Q1, Q2, Q3, Q4).
# Usage, from the repository root: tests/hosts/fmusim_me.sh path/to/fmusim [FMU]
set -euo pipefail
FMUSIM=${1:?usage: $0 path/to/fmusim [FMU]}
FMU=${2:-target/fmu/DrivelineClunk.fmu}
OUT=target/fmusim
mkdir -p "$OUT"
for event in tipin_B tipout_B; do
    for tolerance in default 1e-6 1e-8; do
        for output in 1e-3 1e-5; do
            extra=()
            [[ $tolerance != default ]] && extra=(--tolerance "$tolerance")
            result="$OUT/${event}_${tolerance}_${output}.csv"
            "$FMUSIM" --interface-type me --solver cvode "${extra[@]}" \
                --input-file "docs/paper/scenarios/${event}_in.csv" --start-value clunk.windowStart 0.1 \
                --output-interval "$output" --output-variable clunk.Q1 --output-variable clunk.Q2 \
                --output-variable clunk.Q3 --output-variable clunk.Q4 --output-file "$result" "$FMU"
            echo "$event rtol $tolerance output $output: $(tail -n 1 "$result")"
        done
    done
done
