"""Run the official `eai-eval --mode evaluate_results` (eai-eval 1.0.5,
unchanged) on a response folder for any of the 8 pairs, on this machine.

  python evaluate_results.py --dataset virtualhome|behavior --eval-type TASK \
      --llm-response-path DIR --output-dir OUT

The arguments are the `eai-eval` command's own. It calls the same entry point
(`eai_eval.cli.main`) after putting in place, from outside, what the official
code needs and this machine does not have, as `../shared/parity` does:

- BEHAVIOR imports iGibson: goal interpretation and transition modeling
  get the inert stub (`igibson_stub.py`: their scorers only import it, the
  latter through `behavior_eval.agent_eval`), the other two tasks the
  symbolic stand-in (`symbolic_igibson.py`, with the action-sequencing
  environment of `run_symbolic_as.py`), both read from
  `../shared/parity/behavior/tools` (`$EAIW_SHARED_DIR` names another
  shared folder, as for the tests). `random` is seeded to 0 (subgoal
  decomposition draws `or` alternatives from it).
- Transition modeling, both datasets: the official `FD` class would clone and
  build Fast Downward from GitHub on first use; here its driver is the
  `up-fast-downward` installation under `target/fd` (FD 24.06, with the
  retry on 23.06 when the newer translator refuses an undefined object, as
  eaiw and tools/differential/official_tm.py do). Its pool is capped at two
  processes (the official code asks for 32).
- VirtualHome goal interpretation, action sequencing and subgoal
  decomposition need nothing: the harness calls the entry point as it is.

Exit status: the official code's (a Python exception exits 1 with its
traceback). Run with the eai-eval venv's Python.
"""
import argparse
import os
import random
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SHARED = os.environ.get("EAIW_SHARED_DIR") or os.path.join(ROOT, "../shared")
BEHAVIOR_TOOLS = os.path.join(SHARED, "parity/behavior/tools")
# The hybrid driver the differential harness runs (FD 24.06, FD 23.06 on an
# undefined object), so every tool plans with the planner eaiw runs.
sys.path.insert(0, os.path.join(ROOT, "tools/differential"))
from official_tm import capped_pool, install_driver, local_fd  # noqa: E402


def behavior_stand_in(task):
    """The iGibson stand-in the BEHAVIOR `task` needs."""
    if not os.path.isdir(BEHAVIOR_TOOLS):
        sys.exit(f"missing {BEHAVIOR_TOOLS} (the BEHAVIOR stand-ins of ../shared/parity)")
    sys.path.insert(0, BEHAVIOR_TOOLS)
    if task in ("goal_interpretation", "transition_modeling"):
        import igibson_stub
        igibson_stub.install()
    elif task == "action_sequencing":
        import run_symbolic_as  # noqa: F401  (installs the stand-in and its environment on import)
    elif task == "subgoal_decomposition":
        import symbolic_igibson
        symbolic_igibson.install()


def local_fast_downward(work):
    """The official `FD` class with the driver under target/fd, and a pool of two."""
    driver = install_driver(work)
    from virtualhome_eval.evaluation.transition_modeling.scripts import evaluate_results as er

    er.FD = local_fd(driver)
    er.Pool = capped_pool(2)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dataset", choices=["virtualhome", "behavior"], required=True)
    ap.add_argument("--eval-type", required=True)
    ap.add_argument("--llm-response-path", required=True)
    ap.add_argument("--output-dir", required=True)
    a = ap.parse_args()
    out = os.path.abspath(a.output_dir)
    responses = os.path.abspath(a.llm_response_path)
    random.seed(0)
    if a.dataset == "behavior":
        behavior_stand_in(a.eval_type)
    if a.eval_type == "transition_modeling":
        local_fast_downward(os.path.join(out, "fd"))
        # Fast Downward writes `sas_plan` into the working directory.
        os.chdir(out)
    from eai_eval.cli import main as official
    sys.argv = ["eai-eval", "--mode", "evaluate_results", "--dataset", a.dataset,
                "--eval-type", a.eval_type, "--llm-response-path",
                responses, "--output-dir", out, "--num-workers", "1"]
    official()


if __name__ == "__main__":
    main()
