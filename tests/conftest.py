"""Shared fixtures: the embedded reference robot and the text of its robot file."""

import signal
from pathlib import Path

import pytest

import faultarm

PAPER5_TOML = Path(faultarm.__file__).parent / "models" / "paper5.toml"


@pytest.fixture(scope="session")
def paper5() -> faultarm.Robot:
    return faultarm.Robot.load("paper5")


@pytest.fixture(scope="session")
def paper5_text() -> str:
    return PAPER5_TOML.read_text()


def pytest_configure(config):
    """Ctrl-C as at a terminal. A shell without job control starts a background command (``cmd
    &``, ``nohup``) with SIGINT ignored, and every process started from it inherits that: Python
    then installs no KeyboardInterrupt handler, and the tests that send SIGINT to a run see it
    finish instead. Here (pytest and each xdist worker) SIGINT gets Python's handler again, so
    the child processes start with the default disposition, as from a terminal."""
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


def pytest_terminal_summary(terminalreporter):
    """The hostile-input suite's count of generated cases and the violations found (issue 17);
    ``HOSTILE_REPORT=path.json`` also writes every case."""
    import os
    import sys

    check = sys.modules.get("hostile.check")
    if check is None:
        return
    for line in check.summary():
        terminalreporter.write_line(line)
    if os.environ.get("HOSTILE_REPORT"):
        check.write_report(os.environ["HOSTILE_REPORT"])
