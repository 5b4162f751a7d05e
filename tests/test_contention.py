"""benchmarks/contention.py (issue 20): runs side by side are timed; bad options are one line."""

from __future__ import annotations

import sys

import pytest

from benchmark_scripts import load_benchmark

contention = load_benchmark("contention")


def run_main(monkeypatch, *argv: str) -> None:
    monkeypatch.setattr(sys, "argv", ["contention.py", *argv])
    contention.main()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--env", "OMP_WAIT_POLICY"], "--env wants KEY=VALUE (got 'OMP_WAIT_POLICY')"),
        (["--env", "=passive"], "--env wants KEY=VALUE (got '=passive')"),
    ],
)
def test_a_bad_environment_is_one_line_before_anything_runs(monkeypatch, argv, message):
    with pytest.raises(SystemExit) as stop:
        run_main(monkeypatch, *argv)
    assert str(stop.value) == message


def test_a_short_run_alone_and_side_by_side_is_timed(monkeypatch, capsys):
    run_main(
        monkeypatch, "--duration", "0.01", "--threads", "1", "--modes", "alone,pair",
        "--env", "OMP_WAIT_POLICY=passive",
    )  # fmt: skip
    lines = capsys.readouterr().out.strip().splitlines()
    assert "OMP_WAIT_POLICY=passive" in lines[0] and "1 threads" in lines[0]
    assert lines[1].lstrip().startswith("alone:") and "(1.00x alone)" in lines[1]
    assert lines[2].lstrip().startswith("pair :") and lines[2].count(" s") >= 2


def test_an_unknown_mode_is_named_before_anything_runs(monkeypatch):
    with pytest.raises(SystemExit, match="unknown mode 'trio'"):
        run_main(monkeypatch, "--duration", "0.01", "--threads", "1", "--modes", "trio")
