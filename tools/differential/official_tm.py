"""Run the official transition-modeling scorer (eai-eval 1.0.5,
`virtualhome_eval/evaluation/transition_modeling/scripts/evaluate_results.py`,
both datasets) on replies and record, per reply, what it decided.

Input: JSONL {"identifier", "llm_output", "planner": bool} (package
identifiers; from gen_tm.py). Output: JSONL, one line per reply in input
order, {"identifier", "llm_output", "official": {...}}:

    "official": {
        "skipped": bool,            # not in success_task.json: the official worker returns None
        "format_wrong": bool,       # the worker's "format wrong!" return
        "hallucination_num": int, "total_predict_action_num": int,
        "precond": {category: [tp, fp, fn]}, "effect": {category: [tp, fp, fn]},   # non-zero only
        "precond_action": {action: [...]}, "effect_action": {action: [...]},
        "precond_predicate": {pred: [...]}, "effect_predicate": {pred: [...]},
        "domain_sha256": str|None,  # the completed domain the worker hands the planner
        "planner": bool|None,       # Fast Downward solved it; None: not planned (flag off)
        "crash": str|None}          # the worker raised on this reply

Each reply goes through the official `worker_process` itself, unchanged, with
the arguments `evaluate_results` builds for it (one process, no pool). Its
`FD` is the official class with two changes made from outside: the driver is
`up-fast-downward` 0.5.2 (FD 24.06) with a retry on 0.4.2 (FD 23.06) when the
translator refuses an undefined object (the installation `.ci/run` makes
under target/fd, the same pair eaiw uses), and for replies whose `planner`
flag is off the call records the domain and raises instead of planning (the
official worker counts that as not solved; the recorded verdict is None).

Resumes: replies already in the output file are not run again.
Run with PYTHONHASHSEED=0.
"""
import argparse
import hashlib
import json
import os
import sys
import traceback
from types import SimpleNamespace

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FD_NEW = os.path.join(ROOT, "target/fd/0.5.2/up_fast_downward/downward/fast-downward.py")
FD_OLD = os.path.join(ROOT, "target/fd/0.4.2/up_fast_downward/downward/fast-downward.py")

DRIVER = f"""#!{sys.executable}
# Written by tools/differential/official_tm.py: FD 24.06, and FD 23.06 when
# the newer translator refuses an undefined object.
import subprocess, sys
args = sys.argv[1:]
r = subprocess.run([sys.executable, {FD_NEW!r}] + args, capture_output=True, text=True)
out = r.stdout + r.stderr
if "--cleanup" not in args and ("Undefined object" in out or "translate exit code: 31" in out):
    r = subprocess.run([sys.executable, {FD_OLD!r}] + args, capture_output=True, text=True)
    out = r.stdout + r.stderr
sys.stdout.write(out)
sys.exit(r.returncode)
"""


def install_driver(work):
    """Writes DRIVER into `work` after checking both Fast Downward builds are
    installed; returns its path. Every tool that runs the official planner
    code plans with it."""
    for p in (FD_NEW, FD_OLD):
        if not os.path.exists(p):
            sys.exit(f"missing {p}: run .ci/run's Fast Downward install first")
    os.makedirs(work, exist_ok=True)
    driver = os.path.join(work, "fast-downward.py")
    with open(driver, "w") as f:
        f.write(DRIVER)
    os.chmod(driver, 0o755)
    return driver


def local_fd(driver):
    """The official `FD` class (eai-eval 1.0.5) planning with `driver`."""
    from virtualhome_eval.simulation.evolving_graph.pddlgym_planners.fd import FD

    class LocalFD(FD):
        def __init__(self, *args, **kw):
            super(FD, self).__init__()  # PDDLPlanner's: FD's own would install FD from GitHub
            self._exec = driver
            self._alias_flag = "--alias lama-first"
            self._final_flags = ""

    return LocalFD


def capped_pool(limit):
    """A `multiprocessing` pool of at most `limit` processes (the official
    code asks for 32)."""
    import multiprocessing.pool

    class CappedPool(multiprocessing.pool.Pool):
        def __init__(self, processes=None, *a, **k):
            super().__init__(min(processes or limit, limit), *a, **k)

    return CappedPool


class NotPlanned(Exception):
    pass


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dataset", choices=["virtualhome", "behavior"], required=True)
    ap.add_argument("replies")
    ap.add_argument("out")
    ap.add_argument("--work", default=os.path.join(ROOT, "target/differential/tm-work"))
    a = ap.parse_args()
    a.replies, a.out, a.work = (os.path.abspath(p) for p in (a.replies, a.out, a.work))
    driver = install_driver(a.work)
    # Fast Downward writes `sas_plan` into the working directory.
    os.chdir(a.work)

    import logging
    logging.disable(logging.CRITICAL)
    import virtualhome_eval
    from virtualhome_eval.evaluation.transition_modeling.scripts import evaluate_results as er

    state = SimpleNamespace(plan=True, domain=None, planned=None)

    class RecordingFD(local_fd(driver)):
        def plan_from_pddl(self, dom_file, prob_file, *args, **kw):
            with open(dom_file, "rb") as f:
                state.domain = hashlib.sha256(f.read()).hexdigest()
            if not state.plan:
                raise NotPlanned("not planned")
            try:
                plan = super().plan_from_pddl(dom_file, prob_file, *args, **kw)
            except Exception as e:
                state.planned = False
                if os.environ.get("EAIW_TM_DEBUG"):
                    traceback.print_exc()
                raise
            state.planned = True
            return plan

    er.FD = RecordingFD

    dataset = a.dataset
    timeout = 100 if dataset == "virtualhome" else 200
    resource_root = os.path.join(os.path.dirname(virtualhome_eval.__file__), "resources", dataset)
    load = lambda f: json.load(open(os.path.join(resource_root, f)))
    id2action = load("id2action.json")
    id2category = load("id2category_2.json")
    id2task = load("id2task.json")
    success_file_id = load("success_task.json")
    pred2category = load("predicates_category.json")
    gold_action_dict = load("gold_action.json")
    pddl_root = os.path.join(a.work, dataset, "pddl_files")
    pddl_problem_dir = os.path.join(resource_root, "problem_pddl")
    os.makedirs(pddl_root, exist_ok=True)
    categories_set = {
        "object_states", "object_affordance", "object_orientation",
        "spatial_relations", "non-spatial_relations", "object_tools",
    }
    action_set = set(x for acts in id2action.values() for x in acts)
    predicate_set = set(pred2category.keys())

    rows = [json.loads(l) for l in open(a.replies)]
    done = sum(1 for _ in open(a.out)) if os.path.exists(a.out) else 0
    nonzero = lambda d: {k: v for k, v in sorted(d.items()) if any(v)}
    with open(a.out, "a") as out:
        for i, row in enumerate(rows[done:], start=done):
            state.plan, state.domain, state.planned = bool(row.get("planner")), None, None
            args = (
                {"identifier": row["identifier"], "llm_output": row["llm_output"]},
                "diff", dataset, timeout, resource_root, pddl_root, pddl_problem_dir,
                id2action, id2category, id2task, success_file_id, pred2category,
                gold_action_dict, categories_set, action_set, predicate_set,
            )
            d = {"skipped": False, "format_wrong": False, "hallucination_num": 0,
                 "total_predict_action_num": 0, "precond": {}, "effect": {},
                 "precond_action": {}, "effect_action": {}, "precond_predicate": {},
                 "effect_predicate": {}, "domain_sha256": None, "planner": None, "crash": None}
            try:
                result, _log = er.worker_process(args)
            except RecursionError as e:
                result, d["crash"] = None, f"RecursionError: {e}"
            except Exception as e:
                result, d["crash"] = None, f"{type(e).__name__}: {e}"
                traceback.print_exc(limit=2, file=sys.stderr)
            if d["crash"] is None:
                if result is None:
                    d["skipped"] = True
                elif result.get("format_wrong_num") == 1 and len(result) == 1:
                    d["format_wrong"] = True
                else:
                    d["hallucination_num"] = result["hallucination_num"]
                    d["total_predict_action_num"] = result["total_predict_action_num"]
                    d["precond"] = nonzero(result["precond_predicate_type_res"])
                    d["effect"] = nonzero(result["effect_predicate_type_res"])
                    d["precond_action"] = nonzero(result["precond_action_type"])
                    d["effect_action"] = nonzero(result["effect_action_type"])
                    d["precond_predicate"] = nonzero(result["precond_predicate_score"])
                    d["effect_predicate"] = nonzero(result["effect_predicate_score"])
                    d["domain_sha256"] = state.domain
                    d["planner"] = state.planned if state.plan else None
            out.write(json.dumps({"identifier": row["identifier"], "llm_output": row["llm_output"],
                                  "official": d}) + "\n")
            out.flush()
            if (i + 1) % 50 == 0:
                print(f"{i + 1}/{len(rows)}", file=sys.stderr, flush=True)


if __name__ == "__main__":
    main()
