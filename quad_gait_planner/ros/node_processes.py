"""Start and stop this package's nodes as separate processes (there is no ``launch`` on PyPI).

The executables are found as ``ros2 run quad_gait_planner <name>`` finds them, through the ament
index; each process gets the given ROS domain and localhost-only discovery.
"""

from __future__ import annotations

import os
import signal
import subprocess
import tempfile

from ament_index_python.packages import get_package_prefix


def executable(name: str) -> str:
    """Path of an installed node executable: <prefix>/lib/quad_gait_planner/<name>."""
    path = os.path.join(get_package_prefix("quad_gait_planner"), "lib", "quad_gait_planner", name)
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f"{path}: not an installed executable (run make build)")
    return path


def start_node(name: str, domain: int, *ros_args: str, **popen) -> subprocess.Popen:
    """Start an installed node on ROS domain ``domain`` with ``--ros-args`` ros_args (popen:
    more ``subprocess.Popen`` arguments, e.g. a ``preexec_fn``).

    Its output goes to a log file (``process.log_path``), not a pipe: a pipe nobody reads fills
    up and then blocks the node's logging.
    """
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    args = [executable(name)] + (["--ros-args", *ros_args] if ros_args else [])
    log = tempfile.NamedTemporaryFile("w", prefix=f"{name}-", suffix=".log", delete=False)
    with log:
        process = subprocess.Popen(
            args, env=env, stdout=log, stderr=subprocess.STDOUT, text=True, **popen
        )
    process.log_path = log.name
    return process


def node_output(process: subprocess.Popen) -> str:
    """What a node started by start_node has printed so far ("" once it has been stopped)."""
    try:
        with open(process.log_path) as log:
            return log.read()
    except FileNotFoundError:
        return ""


def stop_node(process: subprocess.Popen, timeout: float = 10.0) -> str:
    """Stop a node process (SIGINT, then SIGKILL) and return what it printed."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=timeout)
    output = node_output(process)
    if os.path.exists(process.log_path):
        os.unlink(process.log_path)
    return output
