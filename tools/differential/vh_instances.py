"""The VirtualHome dev instances as the official evaluator builds them: for
each action-sequencing / goal-interpretation instance of scene 1, its entry of
`task_state_LTL_formula_accurate.json`, the official planner and its gold
actions (`construct_planner`). Shared by the reply generators."""
import json
import os


def planners(pkg):
    """Yields (file id, task entry, planner, gold action lines) in file order."""
    from virtualhome_eval.simulation.evolving_graph import utils
    from virtualhome_eval.simulation.evolving_graph.eval_utils import construct_planner

    data = os.path.join(pkg, "dataset", "programs_processed_precond_nograb_morepreconds")
    res = os.path.join(pkg, "resources", "virtualhome")
    tasks = json.load(open(os.path.join(res, "task_state_LTL_formula_accurate.json")))["scene_1"]
    eq, props, placing = utils.load_name_equivalence(), utils.load_properties_data(), utils.load_object_placing()
    for task in tasks.values():
        for fid, entry in task.items():
            mp, _, gd_actions, _, _ = construct_planner(eq, props, placing, 1, fid, data)
            yield fid, entry, mp, gd_actions
