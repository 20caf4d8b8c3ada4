#!/usr/bin/env bash
# Builds the transition-modeling differential fixture of one environment:
# seeded replies (gen_tm.py), the official scorer's decision for each
# (official_tm.py, Fast Downward on the replies flagged for the planner),
# packed as tests/fixtures/differential/<env>_transition_modeling.jsonl.gz.
#
# usage: tools/differential/run_tm.sh ENV SEED PER_INSTANCE PLANNER_PER_INSTANCE [pack]
#   ENV: virtualhome | behavior; `pack` only packs what is decided so far.
# Sizes of the committed corpus: virtualhome 1 12 2; behavior 1 30 6 and
# 2 6 0 (logic-form only). `pack` packs every seed decided for ENV.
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
# Packs every seed decided so far for this environment (seed order).
"$py" - "$work" "$env" "tests/fixtures/differential/${env}_transition_modeling.jsonl.gz" <<'PY'
import glob, gzip, json, re, sys
work, env, dest = sys.argv[1:]
count = planned = 0
seeds = sorted(int(m.group(1)) for f in glob.glob(f"{work}/{env}-*.dec.jsonl")
               if (m := re.search(rf"{env}-(\d+)\.dec\.jsonl$", f)))
with gzip.open(dest, "wt") as out:
    for seed in seeds:
        gens = [json.loads(l)["gen"] for l in open(f"{work}/{env}-{seed}.jsonl")]
        for i, l in enumerate(open(f"{work}/{env}-{seed}.dec.jsonl")):
            d = json.loads(l)
            d["gen"] = gens[i]
            planned += d["official"]["planner"] is not None
            out.write(json.dumps(d) + "\n")
            count += 1
print(f"{dest}: {count} replies (seeds {seeds}), {planned} with a planner verdict")
PY
