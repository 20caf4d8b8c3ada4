#!/usr/bin/env bash
# Builds the transition-modeling differential fixture of one environment:
# seeded replies (gen_tm.py), the official scorer's decision for each
# (official_tm.py, Fast Downward on the replies flagged for the planner),
# packed as tests/fixtures/differential/<env>_transition_modeling.jsonl.gz.
#
# usage: tools/differential/run_tm.sh ENV SEED PER_INSTANCE PLANNER_PER_INSTANCE [pack]
#   ENV: virtualhome | behavior; `pack` only packs what is decided so far.
# Sizes of the committed corpus: virtualhome 1 12 2, behavior 1 30 6.
# Needs the official evaluator's venv and Fast Downward under target/ (.ci/run
# installs both; EAIW_EAI_EVAL_VENV overrides the venv). Work files go to
# target/differential/tm/; a rerun resumes where the official run stopped.
set -euo pipefail
cd "$(dirname "$0")/../.."
env=$1 seed=$2 per=$3 planned=$4 mode=${5:-run}
venv=${EAIW_EAI_EVAL_VENV:-target/eai-eval/venv}
py="$venv/bin/python"
work=target/differential/tm
mkdir -p "$work"
export PYTHONHASHSEED=0
replies=$work/$env-$seed.jsonl
[ -s "$replies" ] ||
  "$py" tools/differential/gen_tm.py "$replies" --env "$env" --seed "$seed" \
    --per-instance "$per" --planner-per-instance "$planned" \
    --peer "../shared/peer-outputs/v2/${env}_transition_modeling_outputs.json"
[ "$mode" = pack ] ||
  "$py" tools/differential/official_tm.py --dataset "$env" "$replies" "$work/$env-$seed.dec.jsonl"

mkdir -p tests/fixtures/differential
"$py" - "$replies" "$work/$env-$seed.dec.jsonl" "tests/fixtures/differential/${env}_transition_modeling.jsonl.gz" <<'PY'
import gzip, json, sys
replies, decisions, dest = sys.argv[1:]
gens = [json.loads(l)["gen"] for l in open(replies)]
count = planned = 0
with gzip.open(dest, "wt") as out:
    for i, l in enumerate(open(decisions)):
        d = json.loads(l)
        d["gen"] = gens[i]
        planned += d["official"]["planner"] is not None
        out.write(json.dumps(d) + "\n")
        count += 1
print(f"{dest}: {count} replies, {planned} with a planner verdict")
PY
