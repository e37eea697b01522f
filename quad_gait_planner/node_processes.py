"""Start and stop this package's nodes as separate processes (there is no ``launch`` on PyPI).

The executables are found as ``ros2 run quad_gait_planner <name>`` finds them, through the ament
index; each process gets the given ROS domain and localhost-only discovery.
"""
from __future__ import annotations

import os
import signal
import subprocess

from ament_index_python.packages import get_package_prefix


def executable(name: str) -> str:
    """Path of an installed node executable: <prefix>/lib/quad_gait_planner/<name>."""
    path = os.path.join(get_package_prefix("quad_gait_planner"), "lib", "quad_gait_planner", name)
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f"{path}: not an installed executable (run make build)")
    return path


def start_node(name: str, domain: int, *ros_args: str) -> subprocess.Popen:
    """Start an installed node on ROS domain ``domain`` with ``--ros-args`` ros_args."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    args = [executable(name)] + (["--ros-args", *ros_args] if ros_args else [])
    return subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def stop_node(process: subprocess.Popen, timeout: float = 10.0) -> str:
    """Stop a node process (SIGINT, then SIGKILL) and return what it printed."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=timeout)
    return process.stdout.read() if process.stdout else ""
