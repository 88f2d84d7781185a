#!/usr/bin/env bash
# Whole-process `limb simulate` over 1000 s of Figure 5 (DOP853, rtol = atol = 1e-10,
# trajectory written every 0.01 s) against SciPy's solve_ivp DOP853 with a Python
# right-hand side (leg.py), on the same parameters. Installs NumPy and SciPy into a
# virtual environment beside this script (benches/scipy/.venv, not tracked) on the
# first run. Not part of the test suite. Prints both end states (measured: they agree to
# 2e-7 rad in the angles and 7e-6 rad/s in the rates, two DOP853 codes at 1e-10 over
# 1000 s) and the two commands' wall times over RUNS runs each, interleaved (default 5),
# with the median ratio.
#
# Usage: benches/scipy/compare.sh [RUNS]     (from the repository root)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
runs="${1:-5}"
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet numpy scipy
fi
cargo build --release --quiet -p model-cli --manifest-path "$root/Cargo.toml"
limb="$root/target/release/limb"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$limb" equations --model paper-leg --format json > "$work/params.json"
# The paper's leg compiled into limb (Bulgarian males, paper inertia); the shipped
# paper-leg model file has the same numbers, and leg.py reads them from it.
# Both write their trajectory into a file in the same way (limb's `--out FILE` would
# also fsync it, which SciPy's script does not).
run_limb() {
    "$limb" simulate --theta1 25deg --theta2 25deg --omega1 0.1rad/s --omega2 0.1rad/s \
        --t-end 1000s --sample 0.01s --out - > "$work/limb.csv" 2>/dev/null
}
run_scipy() {
    "$venv/bin/python" "$here/leg.py" "$work/params.json" "$work/scipy.csv"
}
run_limb
run_scipy
echo "end state (t = 1000 s):"
echo "  limb : $(tail -1 "$work/limb.csv" | cut -d, -f1-5)"
echo "  scipy: $(tail -1 "$work/scipy.csv")"
times_limb=()
times_scipy=()
# Bash's own clock ($EPOCHREALTIME, bash 5): forking `date` around each run added 3 to 7 ms,
# a sixth of limb's time.
for _ in $(seq "$runs"); do
    s=$EPOCHREALTIME; run_limb; e=$EPOCHREALTIME
    times_limb+=("$(echo "$e - $s" | bc -l)")
    s=$EPOCHREALTIME; run_scipy 2>/dev/null; e=$EPOCHREALTIME
    times_scipy+=("$(echo "$e - $s" | bc -l)")
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
ml=$(median "${times_limb[@]}")
ms=$(median "${times_scipy[@]}")
echo "wall, median of $runs: limb $ml s, scipy $ms s, scipy/limb $(echo "$ms / $ml" | bc -l | cut -c1-6)"
