#!/usr/bin/env bash
# Coverage-guided fuzzing of eaiw's readers of outside input with cargo fuzz
# (libFuzzer). Seeds each target's corpus from the repository's templates and
# PDDL assets and from ../shared (parity replies, peer outputs: read, never
# committed), then runs every target (or the ones named) for SECS seconds.
# Findings land in tools/fuzz/artifacts/<target>/; the corpora grow in
# tools/fuzz/corpus/<target>/ (both ignored by git).
#
# usage: tools/fuzz/run.sh SECS [TARGET...]
# needs: a nightly toolchain and `cargo install cargo-fuzz`.
set -euo pipefail
cd "$(dirname "$0")/../.."
secs=${1:?usage: tools/fuzz/run.sh SECS [TARGET...]}
shift
targets=("$@")
[ ${#targets[@]} -gt 0 ] ||
  targets=(outputs_file pddl reply_readers template provider_config http_body scorers)
shared=${EAIW_SHARED_DIR:-../shared}
[ -d "$shared/parity" ] || { echo "missing $shared/parity (the seeds)" >&2; exit 1; }

python3 - "$shared" tools/fuzz/corpus <<'PY'
import glob, hashlib, json, os, sys
shared, corpus = sys.argv[1], sys.argv[2]
# in eaiw's Pair::all() order, which the scorers target's first byte indexes
pairs = [f"{e}_{t}" for e in ("virtualhome", "behavior") for t in
         ("goal_interpretation", "subgoal_decomposition", "action_sequencing", "transition_modeling")]
def put(target, data):
    d = os.path.join(corpus, target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, hashlib.sha1(data).hexdigest()), "wb") as f:
        f.write(data)
files = sorted(glob.glob(f"{shared}/peer-outputs/v2/*_outputs.json") +
               glob.glob(f"{shared}/parity/**/*.json", recursive=True))
for path in files:
    try:
        rows = json.load(open(path))
    except Exception:
        continue
    if not isinstance(rows, list):
        continue
    name = os.path.basename(path)
    pair = next((p for p in pairs if name.startswith(p)), None)
    put("outputs_file", json.dumps(rows[:3]))
    for i, row in enumerate(rows[:40]):
        out = row.get("llm_output") if isinstance(row, dict) else None
        if not isinstance(out, str):
            continue
        put("reply_readers", out)
        if pair is not None:
            # the scorers target: pair byte, instance (two bytes), reply
            put("scorers", bytes([pairs.index(pair), 0, i]) + out.encode())
        if "transition_modeling" in name:
            put("pddl", out)
for path in sorted(glob.glob("assets/**/*.pddl", recursive=True)):
    put("pddl", open(path).read())
for path in sorted(glob.glob("templates/**/*.md", recursive=True)):
    put("template", open(path).read())
put("provider_config", '[providers.local]\nbase_url = "http://127.0.0.1:8000/v1"\nmodel = "m"\n'
    'concurrency = 4\ntimeout_secs = 60\n[providers.local.price]\nprompt_per_mtok = 1.0\n'
    '[defaults]\nprovider = "local"\n')
put("http_body", json.dumps({
    "id": "c", "object": "chat.completion", "model": "m",
    "choices": [{"index": 0, "message": {"role": "assistant", "content": "hi",
                 "reasoning_content": "r"}, "finish_reason": "stop"}],
    "usage": {"prompt_tokens": 3, "completion_tokens": 2, "total_tokens": 5}}))
for t in sorted(os.listdir(corpus)):
    print(f"seeds {t}: {len(os.listdir(os.path.join(corpus, t)))}")
PY

for t in "${targets[@]}"; do
  mkdir -p "tools/fuzz/artifacts/$t"
  cargo +nightly fuzz run --fuzz-dir tools/fuzz -s none "$t" "tools/fuzz/corpus/$t" -- \
    -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -artifact_prefix="tools/fuzz/artifacts/$t/" -print_final_stats=1
done
