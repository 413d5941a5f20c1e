"""The exit codes of the commands, and the one way a steadyarm error becomes one."""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from typing import ParamSpec

from steadyarm.errors import SteadyArmError

OK = 0
"""The command did its job (a run that failed with the limiter off is a result)."""
ERROR = 1
"""A steadyarm error (bad scenario, unknown robot, infeasible pose): message on stderr."""
USAGE = 2
"""A bad command line: an option's value out of range, a value that does not parse."""
RUN_FAILED = 3
"""A run the limiter should have held failed (limiter on, no injected fault)."""

P = ParamSpec("P")


def report_error(e: SteadyArmError) -> None:
    """Print ``e`` as one line on stderr: ``steadyarm: <type>: <message>``."""
    print(f"steadyarm: {type(e).__name__}: {e}", file=sys.stderr)


def exits_on_error(command: Callable[P, int]) -> Callable[P, int]:
    """``command`` returning :data:`ERROR` (message on stderr) when it raises a steadyarm error."""

    @functools.wraps(command)
    def run(*args: P.args, **kwargs: P.kwargs) -> int:
        try:
            return command(*args, **kwargs)
        except SteadyArmError as e:
            report_error(e)
            return ERROR

    return run
