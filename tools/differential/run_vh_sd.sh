#!/usr/bin/env bash
# Builds the VirtualHome subgoal-decomposition differential fixture: seeded
# replies, the official code's decision for each (one process, resumable),
# packed as tests/fixtures/differential/virtualhome_subgoal_decomposition.jsonl.gz
# (what tests/differential.rs compares eaiw against).
#
# usage: tools/differential/run_vh_sd.sh SEED PER_INSTANCE [pack]
#   pack: do not run, only pack the decisions made so far (after an interruption)
# Needs the official evaluator's venv (EAIW_EAI_EVAL_VENV overrides
# target/eai-eval/venv) and ../shared (the peer replies under peer-outputs/v2,
# the subgoal parity inputs under parity/virtualhome). Work files go to
# target/differential/virtualhome_subgoal_decomposition-<seed>/; a rerun
# resumes where the official run stopped. Before the first decision it checks
# on 20 replies spread over the corpus that the harness's shortcuts give
# byte-identical decisions to the plain official code (--exact-copies).
# The machine is shared: run it as `nice -n 19 tools/differential/run_vh_sd.sh ...`.
set -euo pipefail
cd "$(dirname "$0")/../.."
seed=$1 per=$2 mode=${3:-run}
pair=virtualhome_subgoal_decomposition
venv=${EAIW_EAI_EVAL_VENV:-target/eai-eval/venv}
py="$venv/bin/python"
peer=../shared/peer-outputs/v2/${pair}_outputs.json
parity=../shared/parity/virtualhome/subgoal_decomposition
for f in "$peer" "$parity"; do [ -e "$f" ] || { echo "missing $f" >&2; exit 1; }; done
work=target/differential/$pair-$seed
mkdir -p "$work"
export PYTHONHASHSEED=0
[ -s "$work/replies.jsonl" ] ||
  "$py" tools/differential/gen_vh_sd.py "$work/replies.jsonl" --seed "$seed" --per-instance "$per" --peer "$peer" --parity "$parity"

if [ "$mode" = run ] && [ ! -s "$work/decisions.jsonl" ]; then
  n=$(wc -l < "$work/replies.jsonl")
  awk -v step=$(( n / 20 > 0 ? n / 20 : 1 )) 'NR % step == 1' "$work/replies.jsonl" | head -20 > "$work/check.jsonl"
  rm -f "$work/check.fast" "$work/check.exact"
  "$py" tools/differential/official_vh_sd.py "$work/check.jsonl" "$work/check.fast" 2>/dev/null
  "$py" tools/differential/official_vh_sd.py --exact-copies "$work/check.jsonl" "$work/check.exact" 2>/dev/null
  cmp "$work/check.fast" "$work/check.exact" || { echo "the shortcuts change the decisions" >&2; exit 1; }
fi

[ "$mode" = pack ] ||
  "$py" tools/differential/official_vh_sd.py "$work/replies.jsonl" "$work/decisions.jsonl" 2>>"$work/official.log"

dest=tests/fixtures/differential/$pair.jsonl.gz
# only whole lines (an interrupted run may have left half of one)
"$py" -c 'import sys; sys.stdout.writelines(l for l in open(sys.argv[1]) if l.endswith("\n"))' "$work/decisions.jsonl" |
  gzip -9n > "$dest.tmp"
mv "$dest.tmp" "$dest"
echo "$dest: $(gzip -dc "$dest" | wc -l) replies"
