"""Run the official VirtualHome evaluator (eai-eval 1.0.5) on replies and
record, per reply, what it decided.

Input: a JSONL file of {"identifier", "llm_output"} (package identifiers, e.g.
"156_1"; the same identifier may repeat). Output: a JSONL file of decisions,
one per reply in input order, {"identifier", "llm_output", "official": {...}}.

--task action_sequencing:
  "official": {
      "gold_test": bool,            # False: the official code skips the instance
      "parsing": int,               # increments of all_parsing_wrong (0, 1 or 2)
      "hallucination": bool, "arity": bool,
      "gold_equal": bool,           # the reply equals the gold program: counted executable, not scored
      "steps": [[action, ok]],      # every executed step in order
      "errors": [[type, action]],   # every runtime error met, in order
      "executable": bool, "matched": [node, edge, action]|None, "success": bool,
      "crash": str|None}            # the official code raised on this reply

--task goal_interpretation:
  "official": {
      "json_error": bool,           # json.loads failed: the reply adds nothing, not even false negatives
      "format_wrong_goals": int,    # goals without their keys
      "hallucination_goals": int,   # goals naming an object outside the relevant ones
      "node": [tp, fp, fn], "edge": [tp, fp, fn], "action": [tp, fp, fn],
      "crash": str|None}

The official `evaluate_results` runs unchanged; decisions are read from its own
log records. A reply on which it raises is recorded as a crash and the run
resumes after it. Run with PYTHONHASHSEED=0 (the action-goal order depends on it).

Speed: 70 % of the official run is `copy.deepcopy` of the per-step state
dicts (plain dicts and lists of ints and strings). By default the harness
gives `evaluate_results` a `copy` whose `deepcopy` round-trips such values
through `marshal` (same values, same order) and hands everything else (the
`EnvironmentState` objects, whose set layout matters) to `copy.deepcopy`.
It also keeps each instance's parsed scene-graph file in memory, and each
instance's planner: action sequencing only reassigns the planner's
`env_state` (reset to the untouched `init_state` before every simulation),
goal interpretation only reads its relevant nodes.
`--exact-copies` turns both off; `run.sh` checks on a sample that both ways
give byte-identical decisions before a long run.
"""
import copy
import marshal
import argparse
import json
import logging
import os
import sys
import tempfile
import traceback
from types import SimpleNamespace

MODULES = {
    task: f"virtualhome_eval.evaluation.{task}.scripts.evaluate_results"
    for task in ("action_sequencing", "goal_interpretation")
}


class Capture(logging.Handler):
    def __init__(self):
        super().__init__(logging.INFO)
        self.records = []

    def emit(self, record):
        self.records.append(record.getMessage())


def fresh(item, official):
    return {"identifier": item["identifier"], "llm_output": item["llm_output"], "official": official}


def parse_gi_log(messages, items):
    """Goal interpretation: the per-reply counts the official log prints."""
    out = []
    d = None
    for m in messages:
        if m.startswith("Task is ") and ", file_id is " in m:
            d = {"json_error": False, "format_wrong_goals": 0, "hallucination_goals": 0,
                 "node": [0, 0, 0], "edge": [0, 0, 0], "action": [0, 0, 0], "crash": None}
            out.append(fresh(items[len(out)], d))
        elif d is None:
            continue
        elif m.endswith("has format wrong output"):
            d["format_wrong_goals"] += 1
        elif m.startswith("format wrong num is "):
            d["json_error"] = True
        elif m.endswith("has hallucination output"):
            d["hallucination_goals"] += 1
        else:
            for kind in ("node", "edge", "action"):
                if m.startswith(f"TP_{kind}_goals: "):
                    nums = dict(p.strip().split(": ") for p in m.split(","))
                    d[kind] = [int(nums[f"{x}_{kind}_goals"]) for x in ("TP", "FP", "FN")]
    return out


def parse_as_log(messages, items):
    """Action sequencing: parse, hallucination and arity checks, every step and error, goals."""
    out = []
    cur = None
    pending_action = None
    for m in messages:
        if m.startswith("Task is ") and ", file_id is " in m:
            cur = fresh(items[len(out)], {
                "gold_test": True, "parsing": 0, "hallucination": False, "arity": False,
                "gold_equal": False, "steps": [], "errors": [], "executable": False,
                "matched": None, "success": False, "crash": None,
            })
            out.append(cur)
            continue
        if cur is None:
            continue
        d = cur["official"]
        if m.endswith("did not pass gold test"):
            d["gold_test"] = False
        elif m.endswith("prediction has format error") or m.endswith("prediction has no prediction"):
            d["parsing"] += 1
        elif m.endswith("has hallucination error"):
            d["hallucination"] = True
        elif m.endswith("has arguments number error"):
            d["arity"] = True
        elif m.startswith("Current action=") or m.startswith("Current action ="):
            pending_action = m.split("=", 1)[1].strip().strip("'\"")
        elif m.startswith("Current action ") and m.endswith(" not executable."):
            d["steps"].append([pending_action, False])
        elif m.startswith("Current action ") and m.endswith(" executable."):
            d["steps"].append([pending_action, True])
        elif m.startswith("Encounter error: "):
            d["errors"].append([m[len("Encounter error: "):], pending_action])
        elif m == "Executable!":
            d["executable"] = True
        elif m.startswith("Predicted: "):
            nums = dict(p.strip().split("=") for p in m[len("Predicted: "):].split(","))
            d["matched"] = [int(nums["node_match_num"]), int(nums["edge_match_num"]), int(nums["action_match_num"])]
        elif m == "EVERYTHING SUCCEED!":
            d["success"] = True
    for c in out:
        d = c["official"]
        if d["gold_test"] and d["parsing"] == 0 and not d["hallucination"] and not d["arity"] and d["matched"] is None:
            d["gold_equal"] = True
            d["executable"] = True
    return out


class FastCopy:
    """`copy` for evaluate_results: marshal round trip for plain data."""

    @staticmethod
    def deepcopy(x, memo=None):
        if type(x) in (dict, list):
            try:
                return marshal.loads(marshal.dumps(x))
            except ValueError:
                pass
        return copy.deepcopy(x, memo)


def cache_scene_files():
    """`get_from_dataset` reads the same ~1 MB JSON file for every reply of an
    instance; keep the parsed file and hand out copies."""
    from virtualhome_eval.simulation.evolving_graph import eval_utils

    read = eval_utils.json.load
    cache = {}

    def load(f, *args, **kwargs):
        name = getattr(f, "name", None)
        if not isinstance(name, str) or "init_and_final_graphs" not in name:
            return read(f, *args, **kwargs)
        if name not in cache:
            cache[name] = marshal.dumps(read(f, *args, **kwargs))
        f.close()
        return marshal.loads(cache[name])

    eval_utils.json = type("json", (), {"load": staticmethod(load), "loads": staticmethod(eval_utils.json.loads), "dump": staticmethod(eval_utils.json.dump), "dumps": staticmethod(eval_utils.json.dumps)})


PARSERS = {"action_sequencing": parse_as_log, "goal_interpretation": parse_gi_log}


def cache_planners(module):
    """One `construct_planner` result per instance."""
    build = module.construct_planner
    cache = {}

    def construct(*args, **kwargs):
        key = (kwargs.get("scenegraph_id"), kwargs.get("script_id"), kwargs.get("dataset_root"))
        if key not in cache:
            cache[key] = build(*args, **kwargs)
        return cache[key]

    module.construct_planner = construct


def run_chunk(task, items, workdir):
    """Runs the official evaluator once over `items`; returns (decisions, crash message or None)."""
    module = sys.modules[MODULES[task]]
    resp = os.path.join(workdir, "resp", "virtualhome", task)
    os.makedirs(resp, exist_ok=True)
    with open(os.path.join(resp, "diff_outputs.json"), "w") as f:
        json.dump(items, f)
    args = SimpleNamespace(
        dataset="virtualhome",
        llm_response_path=os.path.join(workdir, "resp"),
        resource_dir=os.path.join(PKG, "resources"),
        dataset_dir=os.path.join(PKG, "dataset"),
        output_dir=os.path.join(workdir, "out"),
        scene_id=1,
    )
    cap = Capture()
    log = logging.getLogger(MODULES[task])
    log.addHandler(cap)
    crash = None
    try:
        module.evaluate_results(args)
    except ZeroDivisionError:
        pass  # the summary of a chunk with no goals of some kind; per-reply decisions are complete
    except Exception as e:  # the official code raised on the reply in progress
        crash = f"{type(e).__name__}: {e}".strip()
        tb = traceback.extract_tb(e.__traceback__)
        if tb:
            crash += f" ({os.path.basename(tb[-1].filename)}:{tb[-1].lineno})"
    finally:
        log.removeHandler(cap)
    return PARSERS[task](cap.records, items), crash


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", choices=sorted(MODULES), required=True)
    ap.add_argument("replies")
    ap.add_argument("out")
    ap.add_argument("--chunk", type=int, default=200)
    ap.add_argument("--exact-copies", action="store_true", help="leave copy.deepcopy as it is")
    a = ap.parse_args()
    if os.environ.get("PYTHONHASHSEED") != "0":
        sys.exit("run with PYTHONHASHSEED=0")
    import virtualhome_eval
    global PKG
    PKG = os.path.dirname(virtualhome_eval.__file__)
    logging.getLogger().setLevel(logging.WARNING)
    logging.getLogger(MODULES[a.task]).setLevel(logging.INFO)
    import importlib

    module = importlib.import_module(MODULES[a.task])
    if not a.exact_copies:
        module.copy = FastCopy
        cache_scene_files()
        cache_planners(module)

    items = [json.loads(l) for l in open(a.replies) if l.strip()]
    done = 0
    if os.path.exists(a.out):
        done = sum(1 for l in open(a.out) if l.strip())
    with open(a.out, "a") as out, tempfile.TemporaryDirectory() as tmp:
        k = done
        while k < len(items):
            chunk = items[k:k + a.chunk]
            decisions, crash = run_chunk(a.task, chunk, os.path.join(tmp, str(k)))
            if crash is not None:
                if not decisions:
                    sys.exit(f"the official evaluator raised before the first reply: {crash}")
                # the last started reply raised: its decision is the crash alone
                decisions[-1]["official"] = {"crash": crash}
            for d in decisions:
                out.write(json.dumps(d) + "\n")
            out.flush()
            k += len(decisions)
            if not decisions:
                sys.exit(f"no decision for reply {k}: the official log format is not the expected one")
            print(f"{k}/{len(items)}", file=sys.stderr, flush=True)


if __name__ == "__main__":
    main()
