#!/bin/bash
# Run the commands of a plan file (one per line; blank lines and # comments skipped), WORKERS at a time:
#
#   nohup bash benchmarks/run_plan.sh benchmarks/plans/remaining.txt 2 > /dev/null 2>&1 &
#
# Every benchmark script skips finished runs and resumes a run cut off from its last checkpoint, so a plan cut off
# (a session ending) is finished by running it again. Progress: benchmarks/runs/plan/<plan>.log; each command's
# output: benchmarks/runs/plan/<plan>.worker<k>.out.
set -u
PLAN=${1:?usage: run_plan.sh PLAN [WORKERS]}
WORKERS=${2:-2}
cd "$(dirname "$0")/.."
NAME=$(basename "$PLAN" .txt)
DIR=${PLAN_DIR:-benchmarks/runs/plan}
mkdir -p "$DIR"
TODO="$DIR/$NAME.todo"
grep -v '^\s*\(#\|$\)' "$PLAN" > "$TODO"

worker() {
  while true; do
    cmd=$(flock "$TODO.lock" bash -c 'head -n 1 "$0"; sed -i 1d "$0"' "$TODO")
    [ -z "$cmd" ] && return
    echo "$(date '+%F %T') worker $1 start: $cmd" >> "$DIR/$NAME.log"
    bash -c "$cmd" >> "$DIR/$NAME.worker$1.out" 2>&1
    echo "$(date '+%F %T') worker $1 exit $?: $cmd" >> "$DIR/$NAME.log"
  done
}

for k in $(seq "$WORKERS"); do worker "$k" & done
wait
