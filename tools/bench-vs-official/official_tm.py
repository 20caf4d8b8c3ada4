"""The official transition-modeling `evaluate_results` (eai-eval 1.0.5,
unchanged) for the benchmark, with the harness-only changes any offline run
needs: Fast Downward is the PyPI build eaiw also runs (FD 24.06, and FD 23.06
when the newer translator refuses an undefined object), placed where the
official wrapper would otherwise clone and build it, and the worker pool is
capped at this machine's core count (the official code asks for 32 processes;
eaiw runs one planner per core).

usage: python official_tm.py ENV LLM_RESPONSE_ROOT OUTPUT_DIR
  LLM_RESPONSE_ROOT holds ENV/transition_modeling/<model>_outputs.json
"""
import multiprocessing.pool
import os
import sys
from types import SimpleNamespace

# The hybrid driver the differential harness runs (FD 24.06, FD 23.06 on
# an undefined object), so both tools plan with the same planner.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "differential"))
from official_tm import DRIVER, FD_NEW, FD_OLD  # noqa: E402


def main():
    env, responses, out = sys.argv[1], os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3])
    for p in (FD_NEW, FD_OLD):
        if not os.path.exists(p):
            sys.exit(f"missing {p}: run .ci/run's Fast Downward install first")
    work = os.path.join(out, "cwd")
    os.makedirs(work, exist_ok=True)
    os.chdir(work)  # Fast Downward writes its files into the working directory
    driver = os.path.join(work, "fast-downward.py")
    with open(driver, "w") as f:
        f.write(DRIVER)
    os.chmod(driver, 0o755)

    import virtualhome_eval
    from virtualhome_eval.evaluation.transition_modeling.scripts import evaluate_results as er
    from virtualhome_eval.simulation.evolving_graph.pddlgym_planners.fd import FD

    class LocalFD(FD):
        def __init__(self, *args, **kw):
            super(FD, self).__init__()  # FD's own __init__ would clone FD from GitHub
            self._exec = driver
            self._alias_flag = "--alias lama-first"
            self._final_flags = ""

    cores = os.cpu_count() or 1

    class CappedPool(multiprocessing.pool.Pool):
        def __init__(self, processes=None, *a, **k):
            super().__init__(min(processes or cores, cores), *a, **k)

    er.FD = LocalFD
    er.Pool = CappedPool
    args = SimpleNamespace(
        dataset=env,
        output_dir=out,
        llm_response_path=responses,
        resource_dir=os.path.join(os.path.dirname(virtualhome_eval.__file__), "resources"),
    )
    er.evaluate_results(args)


if __name__ == "__main__":
    main()
