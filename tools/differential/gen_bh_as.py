"""BEHAVIOR action sequencing: seeded replies for the differential corpus.

  python gen_bh_as.py OUT.jsonl --seed S --per-demo N [--peer FILE] [--parity DIR]

Writes N replies per demo (100 demos), JSONL {"identifier", "llm_output",
"gen"}, deterministic from the seed as far as the stand-in's graph is (see
README.md: one walk step was seen to be accepted in one process and refused
in another). Sources: the human annotations of the
package, a real outputs file (`--peer`) and the action-sequencing parity
inputs (`--parity`, ../shared/parity/behavior/action_sequencing). Kinds:

- `mutant`: a source plan with 1 to 4 mutations: steps dropped, duplicated,
  swapped, inserted; objects swapped for other objects of the demo or for
  objects of other demos / names no demo has; the other hand; a grasp with
  the hand full; OPEN / CLOSE and TOGGLE_ON / TOGGLE_OFF of objects that
  have the state; a container closed before something is placed inside;
  unknown or misspelt actions; one or two arguments where the other count
  is due; truncation and shuffling.
- `walk`: a random walk of the stand-in's evolving graph
  (../shared/parity/behavior/tools): at each step, up to 12 random actions
  are tried and the first it reports executable is kept; sometimes after a
  prefix of the human annotation.
- every reply is rendered as JSON, as a Python literal, or with a format
  slip (prose around it, a fence, truncation, JSON `true`, a `]` inside a
  name, a missing "object", an empty reply).
"""
import argparse
import contextlib
import copy
import io
import json
import os
import random
import sys

TOOLS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../shared/parity/behavior/tools")
ACTIONS = ["LEFT_GRASP", "RIGHT_GRASP", "LEFT_PLACE_ONTOP", "RIGHT_PLACE_ONTOP", "LEFT_PLACE_INSIDE",
           "RIGHT_PLACE_INSIDE", "RIGHT_RELEASE", "LEFT_RELEASE", "OPEN", "CLOSE", "COOK", "CLEAN", "FREEZE",
           "UNFREEZE", "SLICE", "SOAK", "DRY", "TOGGLE_ON", "TOGGLE_OFF", "LEFT_PLACE_NEXTTO",
           "RIGHT_PLACE_NEXTTO", "LEFT_TRANSFER_CONTENTS_INSIDE", "RIGHT_TRANSFER_CONTENTS_INSIDE",
           "LEFT_TRANSFER_CONTENTS_ONTOP", "RIGHT_TRANSFER_CONTENTS_ONTOP", "LEFT_PLACE_NEXTTO_ONTOP",
           "RIGHT_PLACE_NEXTTO_ONTOP", "LEFT_PLACE_UNDER", "RIGHT_PLACE_UNDER"]
TWO_ARGS = {"LEFT_PLACE_NEXTTO_ONTOP", "RIGHT_PLACE_NEXTTO_ONTOP"}
ODD_ACTIONS = ["TELEPORT", "right_grasp", "GRASP", "NAVIGATE_TO", "BURN", "PLACE_INSIDE", "LEFT_REALEASE"]
UNKNOWN_OBJECTS = ["unicorn_0", "table", "apple_99", "fridge", ""]


def other_hand(a):
    if a.startswith("LEFT_"):
        return "RIGHT_" + a[5:]
    if a.startswith("RIGHT_"):
        return "LEFT_" + a[6:]
    return a


class Demo:
    """A demo's stand-in graph: object names, which have which state."""

    def __init__(self, name, env_cls):
        self.name = name
        self.env_cls = env_cls
        env = env_cls(demo_name=name)
        self.objects = sorted(env.obj_name_to_obj)
        self.with_state = {}
        for n, o in env.obj_name_to_obj.items():
            for st in getattr(o, "states", {}):
                self.with_state.setdefault(type(st).__name__ if not isinstance(st, type) else st.__name__, []).append(n)
        for v in self.with_state.values():
            v.sort()

    def having(self, state):
        return self.with_state.get(state) or self.objects


class Gen:
    def __init__(self, rng, demo, far):
        self.r = rng
        self.d = demo
        self.far = far

    def obj(self):
        r = self.r
        x = r.random()
        if x < 0.06:
            return r.choice(UNKNOWN_OBJECTS)
        if x < 0.12:
            return r.choice(self.far)
        return r.choice(self.d.objects)

    def step(self):
        r = self.r
        a = r.choice(ACTIONS)
        o = self.obj()
        if a in TWO_ARGS:
            o = f"{o}, {self.obj()}"
        return {"action": a, "object": o}

    def mutate(self, plan):
        r = self.r
        p = copy.deepcopy(plan)
        k = r.randrange(16)
        i = r.randrange(len(p)) if p else 0
        if k == 0 and p:
            del p[i]
        elif k == 1 and p:
            p.insert(i, copy.deepcopy(p[i]))
        elif k == 2 and len(p) > 1:
            j = min(len(p) - 1, i + 1) if r.random() < 0.6 else r.randrange(len(p))
            p[i], p[j] = p[j], p[i]
        elif k == 3:
            p.insert(r.randrange(len(p) + 1), self.step())
        elif k == 4 and p:
            parts = [s.strip() for s in str(p[i]["object"]).split(",")]
            parts[r.randrange(len(parts))] = r.choice(self.d.objects)
            p[i]["object"] = ", ".join(parts)
        elif k == 5 and p:
            p[i]["object"] = r.choice(self.far + UNKNOWN_OBJECTS)
        elif k == 6 and p:
            p[i]["action"] = other_hand(str(p[i]["action"]))
        elif k == 7:
            grasps = [j for j, s in enumerate(p) if str(s["action"]).endswith("_GRASP")]
            j = r.choice(grasps) if grasps else i
            p.insert(min(j + 1, len(p)), {"action": r.choice(["LEFT_GRASP", "RIGHT_GRASP"]),
                                          "object": r.choice(self.d.objects)})
        elif k == 8:
            o = r.choice(self.d.having("Open"))
            p.insert(r.randrange(len(p) + 1), {"action": r.choice(["OPEN", "CLOSE"]), "object": o})
        elif k == 9:
            o = r.choice(self.d.having("ToggledOn"))
            p.insert(r.randrange(len(p) + 1), {"action": r.choice(["TOGGLE_ON", "TOGGLE_OFF"]), "object": o})
        elif k == 10:
            ins = [j for j, s in enumerate(p) if "INSIDE" in str(s["action"])]
            if ins:
                j = r.choice(ins)
                p.insert(j, {"action": "CLOSE", "object": p[j]["object"]})
            else:
                p.insert(i, {"action": "CLOSE", "object": r.choice(self.d.having("Open"))})
        elif k == 11 and p:
            p[i]["action"] = r.choice(ODD_ACTIONS)
        elif k == 12 and p:
            if str(p[i]["action"]) in TWO_ARGS:
                p[i]["object"] = str(p[i]["object"]).split(",")[0]
            else:
                p[i]["object"] = f"{p[i]['object']}, {r.choice(self.d.objects)}"
        elif k == 13:
            p = p[: r.randrange(len(p) + 1)]
        elif k == 14:
            r.shuffle(p)
        elif k == 15 and p:
            a = str(p[i]["action"])
            nxt = {"OPEN": "CLOSE", "CLOSE": "OPEN", "TOGGLE_ON": "TOGGLE_OFF", "TOGGLE_OFF": "TOGGLE_ON",
                   "SOAK": "DRY", "DRY": "SOAK", "FREEZE": "UNFREEZE", "UNFREEZE": "FREEZE"}.get(a)
            if nxt:
                p.insert(i + 1, {"action": nxt, "object": p[i]["object"]})
            else:
                p[i]["action"] = r.choice(["CLEAN", "COOK", "SLICE", "SOAK", "FREEZE"])
        return p

    def walk(self, prefix):
        r = self.r
        env = self.d.env_cls(demo_name=self.d.name)
        plan = []
        with contextlib.redirect_stdout(io.StringIO()):
            for s in prefix:
                try:
                    ok = env.apply_action(s["action"], s["object"])
                except Exception:
                    ok = False
                if not ok:
                    break
                plan.append(s)
            for _ in range(r.randint(1, 12)):
                for _ in range(12):
                    a = r.choice(ACTIONS)
                    o = r.choice(self.d.objects)
                    if a in TWO_ARGS:
                        o = f"{o}, {r.choice(self.d.objects)}"
                    try:
                        ok = env.apply_action(a, o)
                    except Exception:
                        ok = False
                    if ok:
                        plan.append({"action": a, "object": o})
                        break
        return plan


def render(r, plan):
    k = r.random()
    if k < 0.55:
        text = json.dumps(plan, indent=r.choice([None, 4]))
    elif k < 0.75:
        text = repr(plan)
    else:
        text = json.dumps(plan, indent=4)
        slip = r.randrange(9)
        if slip == 0:
            text = "Here is the plan:\n" + text + "\nThis achieves the goal."
        elif slip == 1:
            text = "```json\n" + text + "\n```"
        elif slip == 2:
            text = text[: r.randrange(len(text) + 1)]
        elif slip == 3:
            text = json.dumps([dict(s, done=True) for s in plan])
        elif slip == 4 and plan:
            q = copy.deepcopy(plan)
            q[r.randrange(len(q))]["object"] = "box]"
            text = json.dumps(q)
        elif slip == 5 and plan:
            q = copy.deepcopy(plan)
            del q[r.randrange(len(q))]["object"]
            text = json.dumps(q)
        elif slip == 6:
            text = ""
        elif slip == 7:
            text = json.dumps({"actions": plan})
        elif slip == 8:
            text = "[" + ", ".join(json.dumps(s) for s in plan) + ", 'done']"
    return text


def parse_plan(text):
    """A plan list from a reply (first `[` to last `]`), or None."""
    try:
        v = json.loads(text[text.find("["): text.rfind("]") + 1])
    except (ValueError, TypeError):
        return None
    if isinstance(v, list) and all(isinstance(s, dict) and "action" in s and "object" in s for s in v):
        return [{"action": str(s["action"]), "object": str(s["object"])} for s in v]
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--per-demo", type=int, default=50)
    ap.add_argument("--peer")
    ap.add_argument("--parity")
    ap.add_argument("--tools", default=TOOLS)
    a = ap.parse_args()
    sys.path.insert(0, a.tools)
    import run_symbolic_as  # noqa: F401  (installs the stand-in)
    import behavior_eval
    from behavior_eval.evolving_graph.eval_evolving_graph_env import EvalGraphEnv

    root = os.path.dirname(behavior_eval.__file__)
    names = json.load(open(os.path.join(root, "data/demo_names.json")))
    ann = os.path.join(root, "evaluation/action_sequencing/resources/human_annotations")
    sources = {d: [("gold", json.load(open(os.path.join(ann, f"{d}.json"))))] for d in names}
    files = []
    if a.peer:
        files.append(("peer", a.peer))
    if a.parity:
        for v in sorted(x for x in os.listdir(a.parity) if os.path.isdir(os.path.join(a.parity, x, "responses"))):
            for f in sorted(os.listdir(os.path.join(a.parity, v, "responses"))):
                files.append(("parity", os.path.join(a.parity, v, "responses", f)))
    for tag, path in files:
        for e in json.load(open(path)):
            p = parse_plan(e.get("llm_output") or "")
            if p is not None and e["identifier"] in sources:
                sources[e["identifier"]].append((tag, p))
    demos = {d: Demo(d, EvalGraphEnv) for d in names}
    rng = random.Random(a.seed)
    rows = []
    for d in names:
        far = sorted({o for x in names if x != d for o in demos[x].objects} - set(demos[d].objects))
        g = Gen(rng, demos[d], far)
        for _ in range(a.per_demo):
            x = rng.random()
            if x < 0.15:
                gold = sources[d][0][1]
                prefix = gold[: rng.randrange(len(gold) + 1)] if rng.random() < 0.5 else []
                plan, gen = g.walk(prefix), "walk"
            else:
                tag, plan = sources[d][0] if x < 0.55 else rng.choice(sources[d])
                for _ in range(rng.randint(0 if x < 0.2 else 1, 4)):
                    plan = g.mutate(plan)
                gen = f"mutant:{tag}"
            rows.append({"identifier": d, "llm_output": render(rng, plan), "gen": gen})
    # demos mixed, so that any prefix of the file covers all of them
    random.Random(a.seed).shuffle(rows)
    with open(a.out, "w") as out:
        for row in rows:
            out.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
