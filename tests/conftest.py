"""Set-up shared by every test: SIGINT reaches the child processes the tests start, as in a terminal.

Several tests press Ctrl-C on a child (``wbqp compare --workers 2``, ``wbqp play``, the ROS nodes) and check what it
does. A child inherits an ignored or blocked SIGINT from the test process, and Python then leaves it ignored, as it
should for a program started under ``nohup``: the child runs on and the test fails for a reason of its runner, not
of wbqp (seen once in a fresh-clone CI run: both Ctrl-C tests of one xdist worker, the SIGTERM twin passing). Before
each test the test process's SIGINT is made deliverable again (default handler, unblocked in this thread), and a
warning names the test that ran before it in this process if that one left SIGINT ignored or blocked.
"""

from __future__ import annotations

import signal
import warnings

import pytest

_previous: list[str] = ["(none: the first test of this process)"]


@pytest.fixture(autouse=True)
def _sigint_deliverable(request):
    ignored = signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    blocked = signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, [])
    if ignored or blocked:
        warnings.warn(f"SIGINT was {'ignored' if ignored else 'blocked'} in the test process before "
                      f"{request.node.nodeid} (after {_previous[0]}); restored", RuntimeWarning, stacklevel=1)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGINT])
    _previous[0] = request.node.nodeid
    yield
