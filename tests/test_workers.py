"""ksaven.workers: jobs in spawned processes come back in the order given, a failing job is raised after the others
end, bad counts are named, a SIGTERM to the parent stops the workers too; the evaluation in two processes writes
what one process writes."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from ksaven.workers import check_workers, run_jobs, threads_per_worker


def test_results_come_back_in_the_order_given_whatever_ran_first():
    jobs = [(pow, dict(base=2, exp=k)) for k in range(5)]
    assert run_jobs(jobs, 2, cost=[0, 4, 1, 3, 2]) == [1, 2, 4, 8, 16]


def test_a_failing_job_is_raised_after_the_others_end():
    with pytest.raises(ZeroDivisionError):
        run_jobs([(pow, dict(base=2, exp=3)), (pow, dict(base=0, exp=-1))], 2)
    with pytest.raises(TypeError):  # divmod takes no keywords: the error of the job itself, not a pickling one
        run_jobs([(pow, dict(base=3, exp=2)), (divmod, dict(a=1, b=2))], 1)


@pytest.mark.parametrize("bad", [0, -2, 1.5, True, "2"])
def test_a_bad_count_names_the_option(bad):
    with pytest.raises(ValueError, match=r"workers=.*at least 1"):
        check_workers(bad)


def test_threads_are_shared_out_and_never_zero():
    assert [threads_per_worker(w, threads=4) for w in (1, 2, 3, 4, 8)] == [4, 2, 1, 1, 1]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_a_sigterm_to_the_parent_alone_stops_its_workers(tmp_path):
    (tmp_path / "sleepers.py").write_text(
        textwrap.dedent(
            """
            import os, pathlib, time

            def sleep(folder):
                pathlib.Path(folder, f"{os.getpid()}.pid").touch()
                time.sleep(120)
            """
        )
    )
    script = f"from ksaven.workers import run_jobs; run_jobs([(__import__('sleepers').sleep, dict(folder={str(tmp_path)!r}))] * 2, 2)"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    parent = subprocess.Popen([sys.executable, "-c", script], env=env)
    deadline = time.monotonic() + 120
    while len(list(tmp_path.glob("*.pid"))) < 2 and time.monotonic() < deadline and parent.poll() is None:
        time.sleep(0.2)
    workers = [int(p.stem) for p in tmp_path.glob("*.pid")]
    assert len(workers) == 2, "the workers did not start"
    parent.send_signal(signal.SIGTERM)  # the parent alone, as `kill PID` or a scheduler sends it
    assert parent.wait(timeout=60) == -signal.SIGTERM  # it still ends as SIGTERM ends a process
    deadline = time.monotonic() + 30
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not any(_alive(pid) for pid in workers), "a worker was left running"


def test_the_evaluation_in_two_processes_writes_what_one_writes(tmp_path, small_world):
    from ksaven.evaluate.recipe import evaluate_agents

    runs = {}
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        evaluation = evaluate_agents(
            ["random", "oracle"],
            world=small_world,
            out=out,
            splits=["SH/HS", "UH/US"],
            num_episodes=5,
            num_envs=3,
            workers=workers,
            progress=False,
        )
        runs[workers] = evaluation.table, {p.relative_to(out): p.read_text() for p in out.rglob("*.jsonl")}
    assert len(runs[1][1]) == 4 and runs[2] == runs[1]
