"""``recorder``: every topic of the planner and plant nodes into an MCAP file until SIGINT.

    recorder --out run.mcap
"""

from __future__ import annotations

from .. import quiet_start  # noqa: F401

import argparse
import os
import sys
from pathlib import Path

import rclpy
from rclpy.executors import ExternalShutdownException

from ..recording import DEFAULT_TOPICS, McapRecorder


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv if argv is None else argv)
    parser = argparse.ArgumentParser(
        prog="recorder", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--out", type=Path, default=Path("out/recording.mcap"), help="MCAP file to write"
    )
    args = parser.parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = recorder = None
    try:
        node = rclpy.create_node("recorder")
        recorder = McapRecorder(node, args.out, DEFAULT_TOPICS)
        node.get_logger().info(
            f"recording {len(DEFAULT_TOPICS)} topics to {os.path.abspath(args.out)}"
        )
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if recorder is not None:
            recorder.close()
            print(f"wrote {recorder.count} messages to {recorder.path}", flush=True)
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
