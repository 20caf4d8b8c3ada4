"""Run the official BEHAVIOR evaluator (eai-eval 1.0.5) on the symbolic
stand-in of ../shared/parity/behavior/tools and record, per reply, what it
decided.

  python official_bh.py --task action_sequencing|subgoal_decomposition IN.jsonl OUT.jsonl

Input: JSONL of {"identifier", "llm_output", "gen"}. Output: JSONL, one line
per reply in input order, {"identifier", "llm_output", "gen", "official"}.
A rerun appends after the lines OUT already has (resume after interruption).

Each reply goes through the same call the official `evaluate_results` worker
makes for one demo, unchanged:

- action sequencing: `ActionSequenceEvaluator(demo_name=...).evaluate_all(reply)`
  with the stand-in's `EvalEnv` (run_symbolic_as.py). Recorded:
  {"error_type": {...}, "goal_rst": {6 fields}, "steps": [{"action",
  "object", "execution_success", "errors": [[type, reason]]}]}; the reason of
  an `unknown_execution_error` (a traceback) and its `execution_success`
  are left out (null and ""), as the parity tests do.
- subgoal decomposition: `subgoal_sim_utils.evaluate_task(demo, plan_file)`
  on a one-reply plan file, with `random` seeded to 0 before each reply.
  The official code picks `or` alternatives with `random.choice`; where a
  choice between differing alternatives is met, the reply is decided again
  with every choice taking the first alternative (one of the outcomes the
  official code can draw, and the one eaiw reports), and recorded with
  "or_first": true. Recorded: the report tuple as JSON ("report"), its goal
  check ("goal_info") and "or_first".

A reply on which the call raises is recorded as {"crash": message}.

Speed: the subgoal runtime check spends nearly all its time in
`copy.deepcopy` of graph states. By default the harness gives the checker
and graph modules a `copy` whose `deepcopy` is a pickle round trip that
keeps classes, functions and modules by reference (what `deepcopy` treats
as atomic; identity inside one copy is kept by both), with the cyclic
garbage collector paused during the copy, falling back to `copy.deepcopy`
for anything pickle refuses. `--exact-copies` turns it off;
`run_bh.sh` checks on a sample that both ways give byte-identical decisions.
"""
import argparse
import contextlib
import copy
import enum
import gc
import io
import json
import os
import pickle
import random
import sys
import tempfile
import traceback
import types

TOOLS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../shared/parity/behavior/tools")
GOAL_FIELDS = ["all_goal_satisfied_ig", "all_goal_satisfied_graph", "tot_edge_predicates",
               "tot_node_predicates", "satisfied_edge_predicates", "satisfied_node_predicates"]


def plain(v):
    """The report as JSON: tuples as lists, enums and other objects as str."""
    if isinstance(v, dict):
        return {str(k): plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    if isinstance(v, enum.Enum):
        return str(v)
    return str(v)


ATOMIC = (type, types.FunctionType, types.BuiltinFunctionType, types.ModuleType, types.MethodType)


_KEPT = []


def _kept(i):
    return _KEPT[i]


class _Pickler(pickle.Pickler):
    def reducer_override(self, obj):
        if isinstance(obj, ATOMIC) and obj is not _kept:
            _KEPT.append(obj)
            return _kept, (len(_KEPT) - 1,)
        return NotImplemented


def fast_deepcopy(x, memo=None):
    if memo is not None:
        return copy.deepcopy(x, memo)
    buf = io.BytesIO()
    collecting = gc.isenabled()
    gc.disable()  # the cyclic collector would rescan the whole heap many times per copy
    try:
        _Pickler(buf, pickle.HIGHEST_PROTOCOL).dump(x)
        buf.seek(0)
        return pickle.load(buf)
    except Exception:
        return copy.deepcopy(x)
    finally:
        _KEPT.clear()
        if collecting:
            gc.enable()


def use_fast_copies():
    from behavior_eval.evaluation.subgoal_decomposition import checkers
    from behavior_eval.evolving_graph import eval_evolving_graph_env

    fast = types.SimpleNamespace(deepcopy=fast_deepcopy, copy=copy.copy)
    checkers.copy = fast
    eval_evolving_graph_env.copy = fast


def as_decider(tools):
    sys.path.insert(0, tools)
    import run_symbolic_as  # installs the stand-in and patches EvalEnv

    asem = run_symbolic_as.asem

    def decide(demo, reply):
        with contextlib.redirect_stdout(io.StringIO()):
            ase = asem.ActionSequenceEvaluator(demo_name=demo)
            rst = ase.evaluate_all(reply)
        steps = []
        for s in rst["execution_info"] or []:
            errors = [[e["error_type"], "" if e["error_type"] == "unknown_execution_error" else e["error_reason"]]
                      for e in s.get("errors", [])]
            unknown = any(e[0] == "unknown_execution_error" for e in errors)
            steps.append({"action": s["action"], "object": s["object"],
                          "execution_success": None if unknown else s["execution_success"], "errors": errors})
        return {"error_type": plain(rst["error_type"]),
                "goal_rst": {k: rst["goal_rst"][k] for k in GOAL_FIELDS},
                "steps": steps}

    return decide


def sd_decider(tools, scratch, exact):
    sys.path.insert(0, tools)
    import symbolic_igibson

    symbolic_igibson.install()
    from behavior_eval.evaluation.subgoal_decomposition.subgoal_sim_utils import evaluate_task

    if not exact:
        use_fast_copies()

    plan = os.path.join(scratch, "plan_outputs.json")

    draw = random.choice
    met = []

    def watched(seq):
        if any(x != seq[0] for x in seq[1:]):
            met.append(True)
        return draw(seq)

    def run(demo, choice):
        random.seed(0)
        random.choice = choice
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                return evaluate_task(demo, plan)
        finally:
            random.choice = draw

    def decide(demo, reply):
        with open(plan, "w") as f:
            json.dump([{"identifier": demo, "llm_output": reply}], f)
        met.clear()
        report = run(demo, watched)
        if met:
            report = run(demo, lambda seq: seq[0])
        return {"report": plain(list(report[:-1])), "goal_info": plain(report[-1]), "or_first": bool(met)}

    return decide


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", required=True, choices=["action_sequencing", "subgoal_decomposition"])
    ap.add_argument("--tools", default=TOOLS)
    ap.add_argument("--exact-copies", action="store_true", help="plain copy.deepcopy (slow)")
    ap.add_argument("inp")
    ap.add_argument("out")
    a = ap.parse_args()
    done = 0
    if os.path.exists(a.out):
        with open(a.out) as f:
            lines = f.readlines()
        # a line cut by an interruption is dropped and decided again
        while lines and not lines[-1].endswith("\n"):
            lines.pop()
        done = len(lines)
        with open(a.out, "w") as f:
            f.writelines(lines)
    with tempfile.TemporaryDirectory() as scratch:
        decide = as_decider(a.tools) if a.task == "action_sequencing" else sd_decider(a.tools, scratch, a.exact_copies)
        with open(a.inp) as f, open(a.out, "a") as out:
            for i, line in enumerate(f):
                if i < done:
                    continue
                item = json.loads(line)
                try:
                    official = decide(item["identifier"], item["llm_output"])
                except Exception as e:  # the official call raised outside its guards
                    official = {"crash": f"{type(e).__name__}: {e}"}
                    traceback.print_exc()
                out.write(json.dumps(dict(item, official=official)) + "\n")
                out.flush()


if __name__ == "__main__":
    main()
