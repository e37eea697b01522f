"""Imported first by a node executable's module: a SIGINT or SIGTERM while its heavy modules load
(rclpy, casadi, pinocchio: about a second) ends the process with code 0 instead of a
KeyboardInterrupt traceback.  Only in a node executable's process (``sys.argv[0]`` is one of
NODE_EXECUTABLES); ``parameters.run_node`` installs its own handlers once it runs.
"""

from __future__ import annotations

import os
import signal
import sys

NODE_EXECUTABLES = ("planner", "plant", "viewer", "recorder")


def _exit_quietly(signum, frame) -> None:
    raise SystemExit(0)


if os.path.basename(sys.argv[0]) in NODE_EXECUTABLES:
    signal.signal(signal.SIGINT, _exit_quietly)
    signal.signal(signal.SIGTERM, _exit_quietly)
