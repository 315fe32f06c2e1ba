"""The exit codes of the ``slabtrack`` command (docs/user_guide.md, Exit codes): one home, so that the
commands, the entry point and the tests agree.

A script can tell apart "the design failed its check" (1, the verdict is still printed, in ``--json``
too), "I typed something wrong" (2, nothing was computed or written), "the numbers could not be trusted"
(3), "no design satisfies the constraints" (4) and "slabtrack has a bug" (70, ``EX_SOFTWARE`` of BSD
``sysexits.h``).  Commands that report results rather than verdicts (``simulate``, ``stress``, the
studies) exit 0 whatever their verdict fields say.
"""

from __future__ import annotations

from slabtrack.design.result import EXIT_INFEASIBLE

#: The command ran to its end (``check`` / ``rc check``: the design passed).
EXIT_OK = 0
#: ``check`` or ``rc check`` ran and the design failed (its verdict is printed as usual).
EXIT_CHECK_FAILED = 1
#: ``study`` ran to its end but some runs failed (listed; a re-run retries them).
EXIT_RUNS_FAILED = 1
#: Bad input: one line ``error: <field>: <message>``, before any work.
EXIT_BAD_INPUT = 2
#: A numerical self-check failed (the result would not be trustworthy).
EXIT_NUMERICAL = 3
#: Infeasible design request (``design``, ``optimise``): no candidate satisfies every constraint.
EXIT_INFEASIBLE_DESIGN = EXIT_INFEASIBLE
#: An unexpected internal error (a bug): one line, the traceback with ``slabtrack --debug``.
EXIT_INTERNAL = 70
#: Interrupted (Ctrl-C), as a shell reports SIGINT.
EXIT_INTERRUPTED = 130

__all__ = ["EXIT_BAD_INPUT", "EXIT_CHECK_FAILED", "EXIT_INFEASIBLE_DESIGN", "EXIT_INTERNAL", "EXIT_INTERRUPTED",
           "EXIT_NUMERICAL", "EXIT_OK", "EXIT_RUNS_FAILED"]
