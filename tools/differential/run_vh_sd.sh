#!/usr/bin/env bash
# Builds the VirtualHome subgoal-decomposition differential fixture: seeded
# replies, the official code's decision for each (one process, resumable),
# packed as tests/fixtures/differential/virtualhome_subgoal_decomposition.jsonl.gz
# (what tests/differential.rs compares eaiw against).
#
# usage: tools/differential/run_vh_sd.sh SEED PER_INSTANCE SYNTAX_PER_INSTANCE [pack]
#   SYNTAX_PER_INSTANCE: gen_vh_sd.py's grammar probes per instance (the
#   committed corpus: seed 1 with 16 and 0, seed 2 with 0 and 6, seed 3 with 0 and 10,
#   seed 4 with 16 and 0, seed 5 with 0 and 10)
#   pack: do not run, only pack the decisions made so far (after an interruption)
# The fixture holds every seed decided so far, in seed order.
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
seed=$1 per=$2 syntax=$3 mode=${4:-run}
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
  "$py" tools/differential/gen_vh_sd.py "$work/replies.jsonl" --seed "$seed" --per-instance "$per" \
    --syntax-per-instance "$syntax" --peer "$peer" --parity "$parity"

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

# Packs every seed decided so far (seed order), whole lines only (an
# interrupted run may have left half of one).
dest=tests/fixtures/differential/$pair.jsonl.gz
"$py" - "$pair" <<'PY' | gzip -9n > "$dest.tmp"
import glob, re, sys
pair = sys.argv[1]
runs = sorted((int(m.group(1)), f) for f in glob.glob(f"target/differential/{pair}-*/decisions.jsonl")
              if (m := re.search(rf"{pair}-(\d+)/", f)))
for _, f in runs:
    sys.stdout.writelines(l for l in open(f) if l.endswith("\n"))
PY
mv "$dest.tmp" "$dest"
echo "$dest: $(gzip -dc "$dest" | wc -l) replies"
