"""qweb bench: our env, the vector env and the official Selenium env report steps per second."""

from __future__ import annotations

import shutil

import pytest

from trainers.evaluation.bench import bench_env, bench_vector, bench_vs_official

pytestmark = pytest.mark.browser


def test_bench_env_and_vector_count_steps():
    one = bench_env("click-test", 1.0)
    four = bench_vector("click-test", 1.0, 4)
    assert one["steps"] > 0 and one["episodes"] > 0 and four["num_envs"] == 4 and four["steps"] > 0


def test_vs_official_reports_both_and_the_ratio():
    pytest.importorskip("miniwob")
    if shutil.which("chromedriver") is None:
        pytest.skip("Debian chromium-driver not installed")
    r = bench_vs_official("click-test-2", 4.0, rounds=1)
    assert r["ours_task"] == "miniwob:click-test-2"
    assert r["steps_per_second"] > 0 and r["official_steps_per_second"] > 0
    assert r["ratio"] == pytest.approx(r["steps_per_second"] / r["official_steps_per_second"], rel=0.05)
