"""Generate VirtualHome goal-interpretation replies for differential testing,
deterministically from a seed.

Each dev instance gets replies made from its gold goals and, with `--peer
FILE`, from a real reply: goals dropped, duplicated and added; names swapped
for other relevant objects or for objects outside the relevant set; states,
relations and actions changed (case too, and `|` alternatives); keys missing
or misspelt; empty lists and empty goals; and format slips (fences, prose,
single quotes, trailing commas, truncation, a list instead of an object is
left out: the official evaluator raises on it).

Writes JSONL {"identifier", "llm_output", "gen"} (package identifiers).
"""
import argparse
import json
import os
import random
import re

from vh_instances import planners

STATES = ["ON", "OFF", "OPEN", "CLOSED", "PLUGGED_IN", "PLUGGED_OUT", "SITTING", "LYING", "CLEAN", "DIRTY"]
RELATIONS = ["ON", "INSIDE", "CLOSE", "FACING", "HOLDS_RH", "HOLDS_LH", "BETWEEN"]
ACTIONS = ["TOUCH", "WATCH", "DRINK", "EAT", "TYPE", "READ", "LOOKAT", "PUSH", "GREET", "SLEEP", "WASH"]


def load(pkg):
    out = {}
    for fid, entry, mp, _ in planners(pkg):
        names = sorted({t[0] for t in mp.get_relevant_nodes(script_id=fid)})
        every = sorted({n.class_name for n in mp.env_graph.get_nodes()} - set(names))
        id2name = {n.id: n.class_name for n in mp.env_graph.get_nodes()}
        goals = entry["vh_goal"]
        nodes = [{"name": g["class_name"], "state": g["state"]} for g in goals["goal"] if "state" in g]
        edges = [
            {"from_name": id2name.get(g["from_id"], "character"), "relation": g["relation_type"],
             "to_name": id2name.get(g["to_id"], "character")}
            for g in goals["goal"] if "relation_type" in g
        ]
        actions = [{"action": a} for a in goals["actions"]]
        out[fid] = {"names": names, "others": every, "gold": {"node goals": nodes, "edge goals": edges, "action goals": actions}}
    return out


class Gen:
    def __init__(self, rng, inst):
        self.r = rng
        self.inst = inst

    def name(self):
        r = self.r
        if r.random() < 0.12 and self.inst["others"]:
            return r.choice(self.inst["others"])
        return r.choice(self.inst["names"]) if self.inst["names"] else "character"

    def goal(self, kind):
        r = self.r
        if kind == "node goals":
            return {"name": self.name(), "state": r.choice(STATES)}
        if kind == "edge goals":
            return {"from_name": r.choice(["character", self.name()]), "relation": r.choice(RELATIONS), "to_name": self.name()}
        a = r.choice(ACTIONS)
        return {"action": a if r.random() < 0.8 else a.lower() if r.random() < 0.5 else a + "|" + r.choice(ACTIONS)}

    def mutate(self, reply):
        r = self.r
        rep = {k: [dict(g) for g in v] for k, v in reply.items()}
        kind = r.choice(["node goals", "edge goals", "action goals"])
        goals = rep.setdefault(kind, [])
        k = r.randrange(10)
        if k == 0 and goals:
            del goals[r.randrange(len(goals))]
        elif k == 1 and goals:
            goals.append(dict(r.choice(goals)))
        elif k in (2, 3):
            goals.insert(r.randrange(len(goals) + 1), self.goal(kind))
        elif k == 4 and any(goals):
            g = r.choice([g for g in goals if g])
            key = r.choice(list(g))
            if key in ("name", "from_name", "to_name"):
                g[key] = self.name()
            elif key == "state":
                g[key] = r.choice(STATES) if r.random() < 0.8 else g[key].lower()
            elif key == "relation":
                g[key] = r.choice(RELATIONS)
            else:
                g[key] = self.goal(kind)["action"]
        elif k == 5 and any(goals):
            g = r.choice([g for g in goals if g])
            key = r.choice(list(g))
            v = g.pop(key)
            if r.random() < 0.5:
                g[key.replace("_", " ") if "_" in key else key + "s"] = v
        elif k == 6 and goals:
            goals[r.randrange(len(goals))] = {}
        elif k == 7:
            rep[kind] = []
        elif k == 8:
            rep.pop(kind, None)
        elif k == 9 and goals:
            r.shuffle(goals)
        return rep

    def random_reply(self):
        r = self.r
        return {kind: [self.goal(kind) for _ in range(r.randint(0, 4))] for kind in ("node goals", "edge goals", "action goals")}


def render(rng, reply):
    style = rng.random()
    if style < 0.5:
        return json.dumps(reply, indent=2)
    if style < 0.8:
        return json.dumps(reply)
    return "\n".join(
        ["{"] + [f'  "{k}": {json.dumps(v)},' for k, v in reply.items()][:-1]
        + [f'  "{k}": {json.dumps(v)}' for k, v in list(reply.items())[-1:]] + ["}"]
    )


def slip(rng, text):
    k = rng.randrange(7)
    if k == 0:
        return "```json\n" + text + "\n```"
    if k == 1:
        return "The goals are:\n" + text
    if k == 2:
        return text.replace('"', "'")
    if k == 3:
        return text[: rng.randrange(max(1, len(text)))]
    if k == 4:
        return re.sub(r"\]\s*\}\s*$", "],}", text)
    if k == 5:
        return text + "<|eot_id|>"
    return ""


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--per-instance", type=int, default=10)
    ap.add_argument("--peer")
    a = ap.parse_args()
    import virtualhome_eval
    data = load(os.path.dirname(virtualhome_eval.__file__))
    peer = {}
    if a.peer:
        for e in json.load(open(a.peer)):
            m = re.match(r"^scene_1_(.*)$", e["identifier"])
            if m:
                try:
                    v = json.loads(e["llm_output"])
                except ValueError:
                    continue
                if isinstance(v, dict):
                    peer[m.group(1)] = v
    ids = sorted(data, key=lambda s: [int(x) for x in s.split("_")])
    with open(a.out, "w") as out:
        for fid in ids:
            rng = random.Random(f"{a.seed}:{fid}")
            g = Gen(rng, data[fid])
            for _ in range(a.per_instance):
                kind = rng.random()
                if kind < 0.45:
                    rep, name = data[fid]["gold"], "gold"
                    for _ in range(rng.randint(1, 3)):
                        rep = g.mutate(rep)
                elif kind < 0.75 and fid in peer:
                    rep, name = peer[fid], "peer"
                    for _ in range(rng.randint(0, 2)):
                        rep = g.mutate(rep)
                else:
                    rep, name = g.random_reply(), "random"
                text = render(rng, rep)
                if rng.random() < 0.1:
                    text, name = slip(rng, text), name + "+slip"
                out.write(json.dumps({"identifier": fid, "llm_output": text, "gen": name}) + "\n")


if __name__ == "__main__":
    main()
