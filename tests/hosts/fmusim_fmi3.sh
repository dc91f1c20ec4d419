#!/usr/bin/env bash
# DrivelineClunk's FMI 3.0 edition under the Reference-FMUs' fmusim (built by hand,
# docs/fmu.md), in Co-Simulation and in Model Exchange with CVODE: tip-in and
# tip-out B, each run on both editions; prints each run's last row (time, Q1, Q2,
# Q3, Q4) and fails unless the two editions' results are the same to the byte.
# Usage, from the repository root: tests/hosts/fmusim_fmi3.sh path/to/fmusim
set -euo pipefail
FMUSIM=${1:?usage: $0 path/to/fmusim}
OUT=target/fmusim/fmi3
mkdir -p "$OUT"
declare -A EDITIONS=([fmi2]=target/fmu/DrivelineClunk.fmu [fmi3]=target/fmu/fmi3/DrivelineClunk.fmu)
for event in tipin_B tipout_B; do
    for interface in cs me; do
        case $interface in
            cs) settings=(--output-interval 1e-4) ;;
            me) settings=(--solver cvode --tolerance 1e-6 --output-interval 1e-3) ;;
        esac
        for edition in fmi2 fmi3; do
            "$FMUSIM" --interface-type "$interface" "${settings[@]}" \
                --input-file "docs/paper/scenarios/${event}_in.csv" --start-value clunk.windowStart 0.1 \
                --output-variable clunk.Q1 --output-variable clunk.Q2 --output-variable clunk.Q3 \
                --output-variable clunk.Q4 --output-file "$OUT/${event}_${interface}_${edition}.csv" \
                "${EDITIONS[$edition]}"
        done
        cmp "$OUT/${event}_${interface}_fmi2.csv" "$OUT/${event}_${interface}_fmi3.csv"
        echo "$event $interface, both editions: $(tail -n 1 "$OUT/${event}_${interface}_fmi3.csv")"
    done
done
