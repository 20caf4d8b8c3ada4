"""Run the official VirtualHome subgoal-decomposition code (eai-eval 1.0.5)
on replies and record, per reply, what it decided.

  python official_vh_sd.py IN.jsonl OUT.jsonl [--exact-copies]

Input: JSONL of {"identifier", "llm_output", "gen"} (identifiers as in the
prompts, `scene_1_27_2`). Output: JSONL, one line per reply in input order,
{"identifier", "llm_output", "gen", "official"}. A rerun appends after the
lines OUT already has (resume after an interruption; a cut last line is
decided again).

Each reply goes through the call the official `evaluate_results` worker
makes (`simulate_llm_response`), unchanged:
`subgoal_sim_utils.evaluate_task(<resources>/vocabulary.json, 1, file_id,
reply, args)` with `args.resource_dir = <pkg>/resources` and
`args.dataset_dir = <pkg>/dataset` (the `eai-eval` defaults). `random` is
seeded to 0 before each reply and `random.choice` is watched: the official
code picks one alternative of an `or` (in the reply's lines and in the TL
formula) at random; where a choice between differing alternatives is met,
the reply is decided again with every choice taking the first alternative
(one of the outcomes the official code can draw, the one eaiw reports) and
recorded with "or_first": true.

Recorded: "official": {"report": the report tuple as JSON (tuples as lists),
"or_first": bool}, or {"crash": message} where the call raised outside the
official guards (it catches everything, so this is not expected).

Speed: the runtime check deep-copies the planner's `EnvironmentState` (the
whole scene graph) several times per candidate action list. By default the
harness gives the checker, the planner and the environment modules a `copy`
whose `deepcopy` is a pickle round trip that keeps classes, functions and
modules by reference (what `deepcopy` treats as atomic; identity inside one
copy and set and dict orders are kept by both), with the cyclic collector
paused during the copy, falling back to `copy.deepcopy` for anything pickle
refuses; and it keeps every JSON file the code reads (scene graphs, the
vocabulary, the task table) parsed in memory, handing out fresh copies.
`--exact-copies` turns both off; `run_vh_sd.sh` checks on a sample that both
ways give byte-identical decisions before a long run.
"""
import argparse
import contextlib
import copy
import functools
import gc
import io
import json
import marshal
import os
import pickle
import random
import sys
import traceback
import types
from types import SimpleNamespace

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
    if type(x) in (dict, list):
        try:
            return marshal.loads(marshal.dumps(x))
        except ValueError:
            pass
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


# The graph snapshots of the reply in progress (`to_dict()` results the
# runtime checker saves in its histories), by id, and the TL state of each.
SNAPSHOTS = {}
TL_STATES = {}


def checker_deepcopy(x, memo=None):
    """`deepcopy` for checkers.py. Its only dict copies are of fresh
    `to_dict()` results (nothing else holds them): those are kept as they are
    and remembered; a list of remembered snapshots (a history) is copied as a
    new list of the same snapshots, which nothing modifies after they are made
    (the temporal-order check and the goal check only read them)."""
    if memo is None and type(x) is dict:
        SNAPSHOTS[id(x)] = x
        return x
    if memo is None and type(x) is list and x and all(SNAPSHOTS.get(id(e)) is e for e in x):
        return list(x)
    return fast_deepcopy(x, memo)


def use_fast_copies():
    from virtualhome_eval.evaluation.subgoal_decomposition import checkers, state_action_translator
    from virtualhome_eval.simulation.evolving_graph import environment, motion_planner

    fast = types.SimpleNamespace(deepcopy=fast_deepcopy, copy=copy.copy)
    for m in (state_action_translator, environment, motion_planner):
        m.copy = fast
    checkers.copy = types.SimpleNamespace(deepcopy=checker_deepcopy, copy=copy.copy)

    # The goal check turns every snapshot of a finished branch into a TL
    # state; branches share their prefixes, so each snapshot's is made once.
    cls = checkers.SubgoalRuntimeChecker
    translate = cls.get_tl_states_seq

    def get_tl_states_seq(self, raw_states, id_2_name_dict):
        out = []
        for s in raw_states:
            if SNAPSHOTS.get(id(s)) is not s:
                out.extend(translate(self, [s], id_2_name_dict))
                continue
            if id(s) not in TL_STATES:
                TL_STATES[id(s)] = translate(self, [s], id_2_name_dict)[0]
            out.append(TL_STATES[id(s)])
        return out

    cls.get_tl_states_seq = get_tl_states_seq

    # Building a TL state tests every object name against a regex
    # (`has_id`, a pure function of the string) and indexes the object list
    # by name (the same list for every state of an instance; the index is
    # only read): both remembered.
    from virtualhome_eval.tl_formula import simple_tl

    simple_tl.has_id = functools.lru_cache(maxsize=None)(simple_tl.has_id)
    index = simple_tl.build_name_to_id_list_dict
    indexes = {}

    def build_name_to_id_list_dict(objs):
        key = tuple(objs)
        if key not in indexes:
            indexes[key] = index(objs)
        return indexes[key]

    simple_tl.build_name_to_id_list_dict = build_name_to_id_list_dict


def cache_json_files():
    """Every JSON file the per-reply code reads, parsed once; each read gets a
    fresh copy (marshal round trip: same values, same order)."""
    from virtualhome_eval.evaluation.subgoal_decomposition import checkers, subgoal_eval_utils
    from virtualhome_eval.simulation.evolving_graph import utils

    read = json.load
    cache = {}

    def load(f, *args, **kwargs):
        name = getattr(f, "name", None)
        if not isinstance(name, str) or args or kwargs:
            return read(f, *args, **kwargs)
        key = os.path.abspath(name)
        if key not in cache:
            cache[key] = marshal.dumps(read(f))
        return marshal.loads(cache[key])

    shim = types.SimpleNamespace(load=load, loads=json.loads, dump=json.dump, dumps=json.dumps)
    for m in (checkers, subgoal_eval_utils, utils):
        m.json = shim


def plain(v):
    """The report as JSON: tuples as lists, other objects as str."""
    if isinstance(v, dict):
        return {str(k): plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return str(v)


def decider(exact):
    import virtualhome_eval
    from virtualhome_eval.evaluation.subgoal_decomposition.subgoal_sim_utils import (
        evaluate_task, get_scene_id_and_file_id)

    pkg = os.path.dirname(virtualhome_eval.__file__)
    args = SimpleNamespace(resource_dir=os.path.join(pkg, "resources"), dataset_dir=os.path.join(pkg, "dataset"),
                           dataset="virtualhome", scene_id=1)
    vocab_path = os.path.join(args.resource_dir, "vocabulary.json")
    if not exact:
        use_fast_copies()
        cache_json_files()

    draw = random.choice
    met = []

    def watched(seq):
        if any(x != seq[0] for x in seq[1:]):
            met.append(True)
        return draw(seq)

    def run(identifier, reply, choice):
        scene_id, file_id = get_scene_id_and_file_id(identifier)
        random.seed(0)
        random.choice = choice
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                return evaluate_task(vocab_path, scene_id, file_id, reply, args)
        finally:
            random.choice = draw

    def decide(identifier, reply):
        SNAPSHOTS.clear()
        TL_STATES.clear()
        met.clear()
        report = run(identifier, reply, watched)
        if met:
            SNAPSHOTS.clear()
            TL_STATES.clear()
            report = run(identifier, reply, lambda seq: seq[0])
        return {"report": plain(report), "or_first": bool(met)}

    return decide


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--exact-copies", action="store_true", help="plain copy.deepcopy and file reads (slow)")
    ap.add_argument("inp")
    ap.add_argument("out")
    a = ap.parse_args()
    done = 0
    if os.path.exists(a.out):
        with open(a.out) as f:
            lines = f.readlines()
        while lines and not lines[-1].endswith("\n"):
            lines.pop()
        done = len(lines)
        with open(a.out, "w") as f:
            f.writelines(lines)
    decide = decider(a.exact_copies)
    with open(a.inp) as f, open(a.out, "a") as out:
        for i, line in enumerate(f):
            if i < done:
                continue
            item = json.loads(line)
            try:
                official = decide(item["identifier"], item["llm_output"])
            except Exception as e:  # raised outside the official guards
                official = {"crash": f"{type(e).__name__}: {e}"}
                traceback.print_exc()
            out.write(json.dumps(dict(item, official=official)) + "\n")
            out.flush()
            if (i + 1) % 50 == 0:
                print(f"{i + 1} decided", file=sys.stderr, flush=True)


if __name__ == "__main__":
    main()
