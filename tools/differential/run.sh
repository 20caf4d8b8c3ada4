#!/usr/bin/env bash
# Builds one differential fixture: seeded replies for a pair, the official
# evaluator's decision for each, packed as tests/fixtures/differential/<pair>.jsonl.gz
# (what tests/differential.rs compares eaiw against).
#
# usage: tools/differential/run.sh PAIR SEED PER_INSTANCE [SHARDS]
#   PAIR: virtualhome_action_sequencing | virtualhome_goal_interpretation
# Needs the official evaluator's venv (.ci/run builds it under target/eai-eval;
# EAIW_EAI_EVAL_VENV overrides) and, for the peer replies, ../shared/peer-outputs/v2.
# Work files go to target/differential/<pair>-<seed>/; a rerun resumes where the
# official runs stopped. Before the long run it checks on 20 replies that the
# harness's fast copies give byte-identical decisions to plain copy.deepcopy.
set -euo pipefail
cd "$(dirname "$0")/../.."
pair=$1 seed=$2 per=$3 shards=${4:-2}
venv=${EAIW_EAI_EVAL_VENV:-target/eai-eval/venv}
py="$venv/bin/python"
task=${pair#virtualhome_}
case $pair in
  virtualhome_action_sequencing) gen=gen_vh_as.py ;;
  virtualhome_goal_interpretation) gen=gen_vh_gi.py ;;
  *) echo "unknown pair $pair" >&2; exit 2 ;;
esac
peer=../shared/peer-outputs/v2/${pair}_outputs.json
[ -f "$peer" ] || { echo "missing $peer" >&2; exit 1; }
work=target/differential/$pair-$seed
mkdir -p "$work"
export PYTHONHASHSEED=0
[ -s "$work/replies.jsonl" ] ||
  "$py" tools/differential/$gen "$work/replies.jsonl" --seed "$seed" --per-instance "$per" --peer "$peer"

head -20 "$work/replies.jsonl" > "$work/check.jsonl"
rm -f "$work/check.fast" "$work/check.exact"
"$py" tools/differential/official_vh.py --task "$task" "$work/check.jsonl" "$work/check.fast" 2>/dev/null
"$py" tools/differential/official_vh.py --task "$task" --exact-copies "$work/check.jsonl" "$work/check.exact" 2>/dev/null
cmp "$work/check.fast" "$work/check.exact" || { echo "fast copies change the decisions" >&2; exit 1; }

# Shards keep all replies of an instance together (its scene file is cached).
"$py" - "$work" "$shards" <<'EOF'
import json, sys
work, n = sys.argv[1], int(sys.argv[2])
order = {}
rows = [json.loads(l) for l in open(f"{work}/replies.jsonl")]
outs = [open(f"{work}/shard{k}.jsonl", "w") for k in range(n)]
for r in rows:
    k = order.setdefault(r["identifier"], len(order) % n)
    outs[k].write(json.dumps(r) + "\n")
EOF
for k in $(seq 0 $((shards - 1))); do
  "$py" tools/differential/official_vh.py --task "$task" "$work/shard$k.jsonl" "$work/shard$k.dec.jsonl" &
done
wait

mkdir -p tests/fixtures/differential
"$py" - "$work" "$shards" "tests/fixtures/differential/$pair.jsonl.gz" <<'EOF'
import gzip, json, sys
work, n, dest = sys.argv[1], int(sys.argv[2]), sys.argv[3]
count = 0
with gzip.open(dest, "wt") as out:
    for k in range(n):
        gens = [json.loads(l)["gen"] for l in open(f"{work}/shard{k}.jsonl")]
        for i, l in enumerate(open(f"{work}/shard{k}.dec.jsonl")):
            d = json.loads(l)
            d["gen"] = gens[i]
            out.write(json.dumps(d) + "\n")
            count += 1
print(f"{dest}: {count} replies")
EOF
