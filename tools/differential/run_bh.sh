#!/usr/bin/env bash
# Builds one BEHAVIOR differential fixture on the symbolic stand-in: seeded
# replies, the official code's decision for each (one process, resumable),
# packed as tests/fixtures/differential/<pair>.jsonl.gz (what
# tests/differential.rs compares eaiw against).
#
# usage: tools/differential/run_bh.sh PAIR SEED PER_DEMO [pack]
#   PAIR: behavior_action_sequencing | behavior_subgoal_decomposition
#   pack: do not run, only pack the decisions made so far (after an interruption)
# Needs the official evaluator's venv (EAIW_EAI_EVAL_VENV overrides
# target/eai-eval/venv) and ../shared (the stand-in under parity/behavior/tools,
# the peer replies under peer-outputs/v2). Work files go to
# target/differential/<pair>-<seed>/; a rerun resumes where the official run
# stopped. For subgoal decomposition it first checks on 20 replies that the
# harness's fast copies give byte-identical decisions to plain copy.deepcopy.
# The machine is shared: run it as `nice -n 19 tools/differential/run_bh.sh ...`.
set -euo pipefail
cd "$(dirname "$0")/../.."
pair=$1 seed=$2 per=$3 mode=${4:-run}
venv=${EAIW_EAI_EVAL_VENV:-target/eai-eval/venv}
py="$venv/bin/python"
task=${pair#behavior_}
case $pair in
  behavior_action_sequencing) gen=gen_bh_as.py ;;
  behavior_subgoal_decomposition) gen=gen_bh_sd.py ;;
  *) echo "unknown pair $pair" >&2; exit 2 ;;
esac
peer=../shared/peer-outputs/v2/${pair}_outputs.json
parity=../shared/parity/behavior/$task
for f in "$peer" "$parity"; do [ -e "$f" ] || { echo "missing $f" >&2; exit 1; }; done
work=target/differential/$pair-$seed
mkdir -p "$work"
export PYTHONHASHSEED=0
[ -s "$work/replies.jsonl" ] ||
  "$py" tools/differential/$gen "$work/replies.jsonl" --seed "$seed" --per-demo "$per" --peer "$peer" --parity "$parity"

if [ "$mode" = run ] && [ "$pair" = behavior_subgoal_decomposition ] && [ ! -s "$work/decisions.jsonl" ]; then
  head -20 "$work/replies.jsonl" > "$work/check.jsonl"
  rm -f "$work/check.fast" "$work/check.exact"
  "$py" tools/differential/official_bh.py --task "$task" "$work/check.jsonl" "$work/check.fast" 2>/dev/null
  "$py" tools/differential/official_bh.py --task "$task" --exact-copies "$work/check.jsonl" "$work/check.exact" 2>/dev/null
  cmp "$work/check.fast" "$work/check.exact" || { echo "fast copies change the decisions" >&2; exit 1; }
fi

[ "$mode" = pack ] ||
  "$py" tools/differential/official_bh.py --task "$task" "$work/replies.jsonl" "$work/decisions.jsonl" 2>>"$work/official.log"

dest=tests/fixtures/differential/$pair.jsonl.gz
# only whole lines (an interrupted run may have left half of one)
"$py" -c 'import sys; sys.stdout.writelines(l for l in open(sys.argv[1]) if l.endswith("\n"))' "$work/decisions.jsonl" |
  gzip -9n > "$dest.tmp"
mv "$dest.tmp" "$dest"
echo "$dest: $(gzip -dc "$dest" | wc -l) replies"
