#!/usr/bin/env bash
# Throughput of `vprbench submit --slurm` on the local single-node Slurm (tests/slurm/local_slurm.sh, as root):
# one run file split into N = 1, 2, 4 pieces (--cpus 1 each), from a clean output folder every time.
# Prints, per N: wall time from submit to the end of the merge job, the pieces' summed and longest wall time,
# their summed CPU time (user + system), the merge's run, and the overhead per piece = (summed piece CPU time -
# the N = 1 piece's) / N (CPU time: the 2 cores may be shared with other work, which inflates wall times).
#
#   bench/slurm_throughput.sh RUN.yaml DATA_ROOT [N...]
#   SUBMIT_ARGS=--stand-in bench/slurm_throughput.sh experiments/quickstart.yaml - 1 2 4
#   bench/slurm_throughput.sh pitts DIR          # synthesise a Pitts30K-shaped world (+ its PCA) into DIR and time it
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${VPRBENCH:-$here/build/harness/vprbench}
work=$(mktemp -d /tmp/vprbench-slurm-bench.XXXXXX)
cluster=$work/slurm
trap '"$here/tests/slurm/local_slurm.sh" stop "$cluster" >/dev/null 2>&1 || true' EXIT

now() { date +%s.%N; }

if [[ "${1:-}" == pitts ]]; then
  dir=${2:?usage: $0 pitts DIR}
  db=${DB:-32}; q=${QUERIES:-16}
  if [[ ! -f "$dir/data/dataset.yaml" ]]; then
    "$bin" -q synth --preset pitts30k --db "$db" --queries "$q" --out "$dir/data"
  fi
  # The paper applies released PCA models (pca.model): fit one once, so that the timed job is descriptors,
  # search and ranking only.
  if [[ ! -f "$dir/data/pca_order3.pkl" ]]; then
    cat >"$dir/fit.yaml" <<EOF
name: fit
dataset: dataset.yaml
pipeline: {regions: {order: 3}, pca: {components: 256}}
EOF
    "$bin" -q run "$dir/fit.yaml" --data-root "$dir/data" --out "$dir/fit" >/dev/null
    cp "$(ls -d "$dir"/fit/work/*/pca-*/pca.pkl | head -1)" "$dir/data/pca_order3.pkl"
  fi
  cat >"$dir/pitts.yaml" <<EOF
name: pitts-descriptors
dataset: dataset.yaml
pipeline: {regions: {order: 3}, pca: {components: 256, model: pca_order3.pkl}}
EOF
  shift 2
  set -- "$dir/pitts.yaml" "$dir/data" "$@"
fi

config=${1:?usage: $0 RUN.yaml DATA_ROOT [N...]}
data=${2:?usage: $0 RUN.yaml DATA_ROOT [N...]}
shift 2
sizes=("$@")
[[ ${#sizes[@]} -gt 0 ]] || sizes=(1 2 4)

"$here/tests/slurm/local_slurm.sh" start "$cluster" >/dev/null
export SLURM_CONF=$cluster/slurm.conf

# The jobs run this wrapper: it records when each piece and the merge's run started and ended.
cat >"$work/timed.sh" <<EOF
#!/bin/bash
t0=\$(date +%s.%N)
"$bin" "\$@"
rc=\$?
t1=\$(date +%s.%N)
# CPU seconds (user + system) of the program: the second line of \`times\` (children).
times > "\$VPRBENCH_TIMES.\$\$"  # not in a pipe: a subshell would report its own (empty) children
cpu=\$(sed -n 2p "\$VPRBENCH_TIMES.\$\$" | awk '{split(\$1, u, "m"); split(\$2, s, "m"); printf "%.2f", u[1] * 60 + u[2] + s[1] * 60 + s[2]}')
rm -f "\$VPRBENCH_TIMES.\$\$"
echo "\${SLURM_ARRAY_TASK_ID:-merge} \$1 \$t0 \$t1 \$cpu" >> "\$VPRBENCH_TIMES"
exit \$rc
EOF
chmod +x "$work/timed.sh"

printf '| N | wall (submit to merge end) | pieces: wall summed | longest piece | CPU summed | merge run | CPU overhead per piece |\n'
printf '|---:|---:|---:|---:|---:|---:|---:|\n'
base=""
for n in "${sizes[@]}"; do
  out=$work/out-$n
  export VPRBENCH_TIMES=$work/times-$n
  : >"$VPRBENCH_TIMES"
  t0=$(now)
  # DATA_ROOT "-": none (e.g. an experiment with SUBMIT_ARGS=--stand-in); SUBMIT_ARGS: more submit flags.
  data_flag=(--data-root "$data")
  [[ "$data" != "-" ]] || data_flag=()
  # shellcheck disable=SC2086
  merge=$("$bin" -q submit "$config" --slurm --array-size "$n" --cpus 1 "${data_flag[@]}" --out "$out" \
    --program "$work/timed.sh" ${SUBMIT_ARGS:-} | sed -n 's/^merge job \([0-9]*\):.*/\1/p')
  while squeue -h -j "$merge" 2>/dev/null | grep -q .; do sleep 0.2; done
  t1=$(now)
  compgen -G "$out/report/*.md" >/dev/null || { echo "N=$n: no report; merge log:" >&2; cat "$out"/slurm/logs/merge-*.out >&2; exit 1; }
  read -r sum longest cpu merge_s < <(awk '$1 != "merge" && $2 == "run" {d = $4 - $3; s += d; c += $5; if (d > m) m = d}
                                      $1 == "merge" && $2 == "run" {g = $4 - $3}
                                      END {printf "%.2f %.2f %.2f %.2f\n", s, m, c, g}' "$VPRBENCH_TIMES")
  [[ -n "$base" ]] || base=$cpu
  overhead=$(awk -v s="$cpu" -v b="$base" -v n="$n" 'BEGIN {printf "%.2f", (s - b) / n}')
  printf '| %d | %.2f s | %s s | %s s | %s s | %s s | %s s |\n' "$n" "$(awk -v a="$t0" -v b="$t1" 'BEGIN {print b - a}')" \
    "$sum" "$longest" "$cpu" "$merge_s" "$overhead"
done
