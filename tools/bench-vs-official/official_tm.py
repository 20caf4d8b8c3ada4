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
import os
import sys
from types import SimpleNamespace

# The hybrid driver the differential harness runs (FD 24.06, FD 23.06 on
# an undefined object), so both tools plan with the same planner.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "differential"))
from official_tm import capped_pool, install_driver, local_fd  # noqa: E402


def main():
    env, responses, out = sys.argv[1], os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3])
    work = os.path.join(out, "cwd")
    driver = install_driver(work)
    os.chdir(work)  # Fast Downward writes its files into the working directory

    import virtualhome_eval
    from virtualhome_eval.evaluation.transition_modeling.scripts import evaluate_results as er

    er.FD = local_fd(driver)
    er.Pool = capped_pool(os.cpu_count() or 1)
    args = SimpleNamespace(
        dataset=env,
        output_dir=out,
        llm_response_path=responses,
        resource_dir=os.path.join(os.path.dirname(virtualhome_eval.__file__), "resources"),
    )
    er.evaluate_results(args)


if __name__ == "__main__":
    main()
