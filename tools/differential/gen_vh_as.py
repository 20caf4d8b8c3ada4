"""Generate VirtualHome action-sequencing replies for differential testing,
deterministically from a seed.

Every dev instance gets replies made from its gold program and, where
`--peer FILE` names a real outputs file, from that reply too: steps dropped,
duplicated, swapped and inserted; objects swapped for other relevant objects
(near) or scene objects outside the relevant set (hallucinations); WALK to
rooms; FIND omitted; GRAB with full hands; wrong arity; unknown actions and
objects; OPEN/CLOSE and switch/plug steps; random walks over the relevant
objects chosen by their properties; and format slips (fences, prose, single
quotes, list-of-dicts, empty replies).

Writes JSONL {"identifier", "llm_output", "gen"} (package identifiers); `gen`
names the generator that made the reply. Needs the official package
(eai-eval 1.0.5) importable, for the dataset and the official definition of
the relevant objects.
"""
import argparse
import json
import os
import random
import re

from vh_instances import planners

ACTIONS = {
    "DRINK": 1, "EAT": 1, "CUT": 1, "TOUCH": 1, "LOOKAT": 1, "WATCH": 1, "READ": 1,
    "TYPE": 1, "PUSH": 1, "PULL": 1, "MOVE": 1, "SQUEEZE": 1, "SLEEP": 0, "WAKEUP": 0,
    "RINSE": 1, "SCRUB": 1, "WASH": 1, "GRAB": 1, "SWITCHOFF": 1, "SWITCHON": 1,
    "CLOSE": 1, "FIND": 1, "WALK": 1, "OPEN": 1, "POINTAT": 1, "PUTBACK": 2, "PUTIN": 2,
    "RUN": 1, "SIT": 1, "STANDUP": 0, "TURNTO": 1, "WIPE": 1, "PUTON": 1, "PUTOFF": 1,
    "GREET": 1, "DROP": 1, "LIE": 1, "POUR": 2,
}
# Actions on which the official evaluator raises (kept rare: each costs a restart).
CRASHERS = ["LOOKAT_SHORT", "LOOKAT_LONG", "PUTOBJBACK"]

# Property → actions that need it (the executors' affordance checks).
BY_PROP = {
    "GRABBABLE": ["GRAB", "DROP", "PUTON", "TOUCH", "PUSH", "PULL", "MOVE"],
    "CAN_OPEN": ["OPEN", "CLOSE"],
    "HAS_SWITCH": ["SWITCHON", "SWITCHOFF", "TYPE"],
    "HAS_PLUG": ["PLUGIN", "PLUGOUT"],
    "SITTABLE": ["SIT", "STANDUP"],
    "LIEABLE": ["LIE", "STANDUP"],
    "LOOKABLE": ["LOOKAT", "WATCH", "TURNTO"],
    "DRINKABLE": ["DRINK", "POUR"],
    "POURABLE": ["POUR"],
    "EATABLE": ["EAT", "CUT"],
    "READABLE": ["READ"],
    "CLOTHES": ["PUTON", "PUTOFF", "WASH", "SQUEEZE"],
    "SURFACES": ["PUTBACK", "WIPE"],
    "CONTAINERS": ["PUTIN", "OPEN"],
    "RECIPIENT": ["POUR"],
    "MOVABLE": ["PUSH", "PULL", "MOVE"],
}
ACTIONS["PLUGIN"] = 1
ACTIONS["PLUGOUT"] = 1


def load(pkg):
    out = {}
    for fid, entry, mp, gd_actions in planners(pkg):
        goals = entry["vh_goal"]
        nodes = [g for g in goals["goal"] if "state" in g]
        edges = [g for g in goals["goal"] if "relation_type" in g]
        relevant = mp.get_symbolic_goal_nl(nodes, edges, action_goals=goals["actions"])[5]
        objs = {n.id: (n.class_name, n.category, sorted(p.name for p in n.properties)) for n in mp.env_graph.get_nodes()}
        out[fid] = {"gold": [parse_line(a) for a in gd_actions], "relevant": relevant, "objs": objs}
    return out


def parse_line(line):
    a = re.match(r"\[(\w+)\]", line).group(1)
    objs = [(n, int(i)) for n, i in re.findall(r"<([^>]+)>\s*\((\d+)\)", line)]
    return a, objs


def parse_reply(text):
    """The official regex reading of a reply: `"ACTION": [args]` pairs."""
    steps = []
    for key, value in re.findall(r'"(\w+)"\s*:\s*(\[[^\]]*\])', re.sub(r"\s+", " ", text)):
        try:
            args = json.loads(value)
        except ValueError:
            continue
        pairs = [(str(args[i]), args[i + 1]) for i in range(0, len(args) - 1, 2)]
        steps.append((key, pairs))
    return steps


def emit(rng, prog):
    """A reply text for `prog`, in one of the formats models write."""
    def args(objs):
        flat = []
        for n, i in objs:
            flat += [n, str(i) if rng.random() < 0.7 else i]
        return flat

    style = rng.random()
    if style < 0.6:
        body = ", ".join(f'"{a}": {json.dumps(args(o))}' for a, o in prog)
        return "{" + body + "}"
    if style < 0.85:
        return json.dumps([{a: args(o)} for a, o in prog])
    body = ",\n  ".join(f'"{a}": {json.dumps(args(o))}' for a, o in prog)
    return "{\n  " + body + "\n}"


def slip(rng, text):
    k = rng.randrange(7)
    if k == 0:
        return "```json\n" + text + "\n```"
    if k == 1:
        return "Here is the plan:\n" + text + "\nDone."
    if k == 2:
        return text.replace('"', "'")
    if k == 3:
        return text[: rng.randrange(max(1, len(text)))]
    if k == 4:
        return text.rstrip("}") + ",}"
    if k == 5:
        return ""
    return text.replace(": [", ":[", 1)


class Gen:
    def __init__(self, rng, inst):
        self.r = rng
        self.inst = inst
        self.rel = []
        for key, i in inst["relevant"].items():
            name = key[: key.rfind("_")]
            self.rel.append((name, i))
        self.far = [(c, i) for i, (c, cat, _) in inst["objs"].items() if f"{c}_{i}" not in inst["relevant"]]
        self.rooms = [(c, i) for i, (c, cat, _) in inst["objs"].items() if cat == "Rooms"]

    def props(self, obj):
        return self.inst["objs"].get(obj[1], ("", "", []))[2]

    def obj(self):
        return self.r.choice(self.rel) if self.rel else ("character", 65)

    def obj_with(self, prop):
        c = [o for o in self.rel if prop in self.props(o)]
        return self.r.choice(c) if c else None

    def step(self):
        """A random step over relevant objects, chosen by their properties."""
        r = self.r
        if r.random() < 0.3:
            a = r.choice(["WALK", "FIND", "TURNTO"] if r.random() < 0.8 else ["RUN", "LOOKAT", "POINTAT", "GREET"])
            return a, [self.obj()]
        o = self.obj()
        acts = [a for p in self.props(o) for a in BY_PROP.get(p, [])]
        a = r.choice(acts) if acts else r.choice(list(ACTIONS))
        n = ACTIONS[a]
        if n == 0:
            return a, []
        if n == 2:
            dest = self.obj_with("SURFACES" if a == "PUTBACK" else "CONTAINERS") or self.obj()
            return a, [o, dest]
        return a, [o]

    def mutate(self, prog):
        r = self.r
        p = list(prog)
        k = r.randrange(14)
        if k == 0 and p:
            del p[r.randrange(len(p))]
        elif k == 1 and p:
            i = r.randrange(len(p))
            p.insert(i, p[i])
        elif k == 2 and len(p) > 1:
            i, j = r.randrange(len(p)), r.randrange(len(p))
            p[i], p[j] = p[j], p[i]
        elif k == 3:
            p.insert(r.randrange(len(p) + 1), self.step())
        elif k == 4 and p:
            i = r.randrange(len(p))
            a, objs = p[i]
            if objs:
                objs = list(objs)
                objs[r.randrange(len(objs))] = self.obj()
                p[i] = (a, objs)
        elif k == 5 and p and self.far:
            i = r.randrange(len(p))
            a, objs = p[i]
            if objs:
                p[i] = (a, [r.choice(self.far)] + list(objs[1:]))
        elif k == 6:
            walks = [i for i, (a, _) in enumerate(p) if a in ("WALK", "RUN")]
            rooms = [o for o in self.rel if o[1] in dict((i, c) for c, i in self.rooms)] or self.rooms
            if walks and rooms:
                p[r.choice(walks)] = ("WALK", [r.choice(rooms)])
        elif k == 7:
            p = [s for s in p if s[0] != "FIND"]
        elif k == 8:
            grabs = [i for i, (a, _) in enumerate(p) if a == "GRAB"]
            g = self.obj_with("GRABBABLE")
            if grabs and g:
                i = r.choice(grabs)
                p[i:i] = [("WALK", [g]), ("GRAB", [g])] * r.randint(1, 2)
        elif k == 9 and p:
            i = r.randrange(len(p))
            a, objs = p[i]
            p[i] = (a, list(objs) + [self.obj()] if r.random() < 0.5 or not objs else list(objs[:-1]))
        elif k == 10 and p:
            i = r.randrange(len(p))
            a, objs = p[i]
            if r.random() < 0.5:
                p[i] = (r.choice(["JUMP", "PICKUP", "PLACE", "OPEN_DOOR"]), objs)
            elif objs:
                p[i] = (a, [("thing", objs[0][1])] + list(objs[1:]))
        elif k == 11:
            o = self.obj_with("CAN_OPEN")
            if o:
                at = r.randrange(len(p) + 1)
                p[at:at] = [("WALK", [o])] * (r.random() < 0.5) + [(r.choice(["OPEN", "CLOSE"]), [o])]
        elif k == 12:
            o = self.obj_with("HAS_SWITCH") or self.obj_with("HAS_PLUG")
            if o:
                seq = r.choice([["SWITCHON"], ["PLUGIN", "SWITCHON"], ["SWITCHOFF", "PLUGOUT"], ["SWITCHON", "SWITCHOFF"]])
                at = r.randrange(len(p) + 1)
                p[at:at] = [(a, [o]) for a in seq]
        elif k == 13 and p:
            i = r.randrange(len(p))
            p[i] = (r.choice(CRASHERS) if r.random() < 0.05 else p[i][0].capitalize() if r.random() < 0.02 else p[i][0], p[i][1])
        return p

    def walk(self, n):
        return [self.step() for _ in range(n)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--per-instance", type=int, default=60)
    ap.add_argument("--peer", help="a real outputs file whose replies are mutated too")
    ap.add_argument("--ids", help="comma-separated package identifiers (default: all)")
    a = ap.parse_args()
    import virtualhome_eval
    pkg = os.path.dirname(virtualhome_eval.__file__)
    data = load(pkg)
    peer = {}
    if a.peer:
        for e in json.load(open(a.peer)):
            ident = re.sub(r"^scene_1_", "", e["identifier"])
            peer[ident] = parse_reply(e["llm_output"])
    ids = a.ids.split(",") if a.ids else sorted(data, key=lambda s: [int(x) for x in s.split("_")])
    with open(a.out, "w") as out:
        for fid in ids:
            rng = random.Random(f"{a.seed}:{fid}")
            g = Gen(rng, data[fid])
            gold = data[fid]["gold"]
            for _ in range(a.per_instance):
                kind = rng.random()
                if kind < 0.45:
                    prog, name = gold, "gold"
                    for _ in range(rng.randint(1, 3)):
                        prog = g.mutate(prog)
                elif kind < 0.65 and fid in peer:
                    prog, name = peer[fid], "peer"
                    for _ in range(rng.randint(0, 2)):
                        prog = g.mutate(prog)
                elif kind < 0.9:
                    prog, name = g.walk(rng.randint(1, 12)), "walk"
                else:
                    prog, name = gold[: rng.randint(1, max(1, len(gold)))] + g.walk(rng.randint(1, 4)), "prefix_walk"
                text = emit(rng, prog)
                if rng.random() < 0.06:
                    text, name = slip(rng, text), name + "+slip"
                out.write(json.dumps({"identifier": fid, "llm_output": text, "gen": name}) + "\n")


if __name__ == "__main__":
    main()
