"""BEHAVIOR goal interpretation: seeded replies and the official decisions.

  python bh_gi.py OUT.jsonl.gz --seed S --rounds R [--peer FILE]

Makes R rounds of one reply per demo (100 demos), each round from the ground
truth's first options or, with `--peer`, a real reply, mutated: conditions
dropped, duplicated and added; objects swapped for other objects of the demo
or for names no demo has; predicates changed (other states and relations,
case, the `ToggledOn` alias, states no scorer knows); negations added,
removed and flattened (a format error officially); wrong arity; conditions
moved between node and edge goals; and format slips (prose, fences, single
quotes, truncation, nesting, empty). Then runs the official scorer
(`behavior_eval ... goal_interpretation ... evaluate_results`, unchanged,
with the inert iGibson import stub of ../shared/parity/behavior/tools) on
all rounds at once, one model file per round, and writes JSONL.gz
{"identifier", "llm_output", "gen", "official": {overall counts}}.
"""
import argparse
import copy
import gzip
import json
import os
import random
import sys
import tempfile

STUB = os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../shared/parity/behavior/tools")
UNARY = ["cooked", "open", "stained", "dusty", "sliced", "soaked", "toggled_on", "frozen", "burnt", "shiny"]
BINARY = ["ontop", "inside", "nextto", "under", "touching", "onfloor", "attachedto"]
COUNTS = ["num_satisfied_conditions", "num_unsatisfied_conditions", "num_false_positive_conditions", "num_predicted_conditions"]


def inner_of(c):
    """The predicate list of a condition (`["not", [...]]` or a flat one)."""
    return c[1] if c[0] == "not" and isinstance(c[1], list) else c


def objects_of(conds):
    out = set()
    for c in conds:
        out.update(x for x in inner_of(c)[1:] if isinstance(x, str))
    return sorted(out)


def split(conds):
    def is_node(c):
        return len(inner_of(c)) == 2
    return {"node goals": [c for c in conds if is_node(c)], "edge goals": [c for c in conds if not is_node(c)]}


class Gen:
    def __init__(self, rng, objs, all_objs):
        self.r = rng
        self.objs = objs or ["agent.n.01_1"]
        self.all = all_objs

    def obj(self):
        r = self.r
        if r.random() < 0.1:
            return r.choice(["unicorn.n.01_1", "table.n.99_1", "apple.n.01_9"])
        if r.random() < 0.15 and self.all:
            return r.choice(self.all)
        return r.choice(self.objs)

    def cond(self):
        r = self.r
        c = [r.choice(UNARY), self.obj()] if r.random() < 0.5 else [r.choice(BINARY), self.obj(), self.obj()]
        return ["not", c] if r.random() < 0.2 else c

    def mutate(self, conds):
        r = self.r
        cs = copy.deepcopy(conds)
        k = r.randrange(11)
        if k == 0 and cs:
            del cs[r.randrange(len(cs))]
        elif k == 1 and cs:
            cs.append(copy.deepcopy(r.choice(cs)))
        elif k in (2, 3):
            cs.insert(r.randrange(len(cs) + 1), self.cond())
        elif k == 4 and cs:
            inner = inner_of(r.choice(cs))
            if len(inner) > 1:
                inner[r.randrange(1, len(inner))] = self.obj()
        elif k == 5 and cs:
            inner = inner_of(r.choice(cs))
            inner[0] = r.choice(UNARY if len(inner) == 2 else BINARY)
        elif k == 6 and cs:
            inner = inner_of(r.choice(cs))
            inner[0] = r.choice([inner[0].upper(), inner[0].capitalize(), "ToggledOn", inner[0] + "_x"])
        elif k == 7 and cs:
            i = r.randrange(len(cs))
            c = cs[i]
            if c[0] == "not" and isinstance(c[1], list):
                cs[i] = c[1] if r.random() < 0.7 else ["not"] + c[1]
            else:
                cs[i] = ["not", c] if r.random() < 0.7 else ["NOT", c]
        elif k == 8 and cs:
            inner = inner_of(r.choice(cs))
            if len(inner) > 2 and r.random() < 0.5:
                inner.pop()
            else:
                inner.append(self.obj())
        elif k == 9:
            r.shuffle(cs)
        elif k == 10 and cs:
            cs = cs[: r.randrange(len(cs) + 1)]
        return cs


def render(rng, conds):
    rep = split(conds)
    if rng.random() < 0.15:
        a, b = rep["node goals"], rep["edge goals"]
        if a and rng.random() < 0.5:
            b.append(a.pop())
        elif b:
            a.append(b.pop())
    text = json.dumps(rep, indent=rng.choice([None, 2]))
    if rng.random() < 0.1:
        k = rng.randrange(7)
        text = [
            "Sure! Here is the answer:\n" + str(rep) + "\nHope this helps.",
            "```json\n" + text + "\n```",
            text[:-1],
            '{"answer": ' + text + "}",
            text.replace('"edge goals"', "edge goals", 1),
            "",
            text.replace("]]", "]],", 1),
        ][k]
    return text


def official(rounds, stub_dir):
    """Runs the official scorer once over all rounds, one model file per round,
    and returns the per-demo results of each. Model names have one length: the
    official scorer opens the first file whose name *contains* the model name,
    so `r1` would read `r10_outputs.json`."""
    sys.path.insert(0, stub_dir)
    import igibson_stub

    igibson_stub.install()
    from behavior_eval.evaluation.goal_interpretation.scripts.evaluate_results import evaluate_results

    names = [f"round{k:04d}" for k in range(len(rounds))]
    with tempfile.TemporaryDirectory() as tmp:
        resp = os.path.join(tmp, "resp")
        out = os.path.join(tmp, "out")
        os.makedirs(resp)
        for name, items in zip(names, rounds):
            with open(os.path.join(resp, f"{name}_outputs.json"), "w") as f:
                json.dump(items, f)
        evaluate_results(resp, out)
        return [
            json.load(open(os.path.join(out, "log", "detailed_analyses", f"{name}_detailed_analysis.json")))
            for name in names
        ]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rounds", type=int, default=30)
    ap.add_argument("--peer")
    ap.add_argument("--stub-dir", default=STUB)
    a = ap.parse_args()
    sys.path.insert(0, a.stub_dir)
    import igibson_stub

    igibson_stub.install()
    import behavior_eval

    root = os.path.dirname(behavior_eval.__file__)
    gt = json.load(open(os.path.join(root, "evaluation/goal_interpretation/resources/data/all_conditions.json")))
    demos = json.load(open(os.path.join(root, "data/demo_names.json")))
    all_objs = sorted({o for d in demos for opts in gt[d]["goal_conditions"].values() for o in objects_of(opts[0])})
    peer = {}
    if a.peer:
        for e in json.load(open(a.peer)):
            try:
                v = json.loads(e["llm_output"])
                peer[e["identifier"]] = v.get("node goals", []) + v.get("edge goals", [])
            except (ValueError, AttributeError, TypeError):
                pass
    rounds, gens = [], []
    rng = random.Random(a.seed)
    for k in range(a.rounds):
        items, names = [], []
        for d in demos:
            first = [c for opts in gt[d]["goal_conditions"].values() for c in opts[0]]
            g = Gen(rng, objects_of(first), all_objs)
            if rng.random() < 0.6 or d not in peer:
                conds, name = first, "gold"
            else:
                conds, name = peer[d], "peer"
            for _ in range(rng.randint(0 if name == "peer" else 1, 3)):
                conds = g.mutate(conds)
            items.append({"identifier": d, "llm_output": render(rng, conds)})
            names.append(name)
        rounds.append(items)
        gens.append(names)
    decided = official(rounds, a.stub_dir)
    n = 0
    with gzip.open(a.out, "wt") as out:
        for items, names, detail in zip(rounds, gens, decided):
            for item, name in zip(items, names):
                overall = detail[item["identifier"]]["overall"]
                item = dict(item, gen=name, official={k: overall[k] for k in COUNTS})
                out.write(json.dumps(item) + "\n")
                n += 1
    print(f"{a.out}: {n} replies", file=sys.stderr)


if __name__ == "__main__":
    main()
