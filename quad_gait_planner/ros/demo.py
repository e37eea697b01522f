"""``make demo``: the planner and the plant walking a robot through a series of step commands.

Starts both nodes as processes (the plant on simulated time, as fast as it can), sends the
commands one after another, prints a row per command (solved per and yh, planned and measured
smallest margin, distance walked, tip/slip/fall events) and writes plots of the planned against
the measured ZMP over the support polygons, and of the body's path.  The run's topics are recorded
into an MCAP file (``--mcap``, default ``<out>/<robot>/demo.mcap``) that Foxglove opens.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from quad_gait_msgs.msg import ContactState, GaitPlan, PlantStatus, StepCommand
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy

from .node_processes import node_output, start_node, stop_node
from .recording import DEMO_TOPICS, McapRecorder
from ..model.robot_model import ROBOT_NAMES, load_robot
from ..sim.engines import PHYSICS
from ..model.summary import print_summary
from .planner_messages import stance_from_mask
from .stamps import seconds_of
from ..gait.support_polygon import SupportPolygon

DEFAULT_COMMANDS = {
    "default": [(0.2, 0.05, 0.05), (0.2, 0.05, 0.05), (0.16, 0.04, 0.05), (0.2, 0.06, 0.05)],
    "solo12": [(0.1, 0.03, 0.03), (0.1, 0.03, 0.03), (0.08, 0.03, 0.028), (0.1, 0.04, 0.03)],
}
"""(length [m], height [m], speed [m/s]) of the demo's commands for the paper's robot and
Solo-12; any other robot walks four cycles of its default command (``demo_commands``)."""


def demo_commands(name: str) -> list:
    """The demo's commands for a robot: DEFAULT_COMMANDS', else its default command four
    times."""
    if name in DEFAULT_COMMANDS:
        return DEFAULT_COMMANDS[name]
    return [load_robot(name).default_command] * 4


READY_TIMEOUT = 600.0  # [s] the first start on a machine compiles the symbolic model to C
ANSWER_TIMEOUT = 300.0  # [s] for one command: plan, then execution in the plant


def _parse_commands(text: str) -> list[tuple[float, float, float]]:
    commands = []
    for item in text.split(";"):
        values = [float(v) for v in item.split(",")]
        if len(values) != 3:
            raise argparse.ArgumentTypeError(f"commands: {item!r} is not 'length,height,speed'")
        commands.append(tuple(values))
    return commands


class DemoClient:
    """The demo's own rclpy node: publishes commands and collects what the nodes report."""

    def __init__(self, domain: int):
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("demo", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.plans, self.status, self.contacts, self.odometry = [], [], [], []
        self.node.create_subscription(GaitPlan, "gait_plan", self.plans.append, reliable)
        self.node.create_subscription(PlantStatus, "plant_status", self.status.append, reliable)
        self.node.create_subscription(
            ContactState, "contact_state", self.contacts.append, reliable
        )
        self.node.create_subscription(Odometry, "odom", self.odometry.append, reliable)
        self.publisher = self.node.create_publisher(StepCommand, "step_command", reliable)

    def wait(self, predicate, timeout: float, what: str, processes) -> None:
        """Spin until predicate() holds; raise with ``what`` after ``timeout`` seconds."""
        deadline, last_note = time.monotonic() + timeout, time.monotonic()
        while not predicate():
            for process in processes:
                if process.poll() is not None:
                    raise RuntimeError(
                        f"a node exited while waiting for {what}:\n{stop_node(process)[-3000:]}"
                    )
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")
            if time.monotonic() - last_note > 15.0:
                print(f"  ... still waiting for {what}", flush=True)
                last_note = time.monotonic()
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)


def _plot(plans: list, contacts: list, odometry: list, out: Path, robot_name: str) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(11, 6))
    for plan in plans:
        count = len(plan.time)
        feet = np.asarray(plan.foot_positions).reshape(count, 4, 3)[:, :, :2]
        stance = stance_from_mask(plan.contact_mask)
        changes = [0] + [k for k in range(1, count) if (stance[k] != stance[k - 1]).any()]
        for k in changes:
            vertices = SupportPolygon.from_points(feet[k][stance[k]]).vertices
            closed = np.vstack([vertices, vertices[:1]])
            axis.plot(closed[:, 0], closed[:, 1], color="tab:blue", alpha=0.3, lw=1)
        axis.plot(plan.planned_zmp_x, plan.planned_zmp_y, color="tab:red", lw=1.5)
    measured = np.array(
        [
            [c.centre_of_pressure.x, c.centre_of_pressure.y]
            for c in contacts
            if c.centre_of_pressure_valid
        ]
    )
    if len(measured):
        axis.plot(measured[:, 0], measured[:, 1], color="tab:green", lw=1, alpha=0.8)
    axis.plot([], [], color="tab:blue", label="support polygons (planned)")
    axis.plot([], [], color="tab:red", label="planned ZMP")
    axis.plot([], [], color="tab:green", label="measured centre of pressure (plant)")
    axis.set_aspect("equal")
    axis.set_xlabel("x [m]")
    axis.set_ylabel("y [m]")
    axis.legend(loc="upper left", fontsize=8)
    axis.set_title(f"{robot_name}: planned ZMP and measured centre of pressure")
    zmp_path = out / "zmp_planned_vs_measured.png"
    figure.tight_layout()
    figure.savefig(zmp_path, dpi=110)
    plt.close(figure)

    figure, axis = plt.subplots(figsize=(11, 4))
    for index, plan in enumerate(plans):
        planned = np.asarray(plan.base_positions).reshape(-1, 3)[:, :2]
        axis.plot(
            planned[:, 0],
            planned[:, 1],
            color="k",
            ls="--",
            lw=1,
            label="planned body path" if index == 0 else None,
        )
    path = np.array([[o.pose.pose.position.x, o.pose.pose.position.y] for o in odometry])
    if len(path):
        axis.plot(
            path[:, 0], path[:, 1], color="tab:orange", lw=1.5, label="measured body path (plant)"
        )
    axis.set_xlabel("x [m]")
    axis.set_ylabel("y [m]")
    axis.set_aspect("equal")
    axis.legend(fontsize=8)
    axis.set_title(f"{robot_name}: the body's path")
    body_path = out / "body_path.png"
    figure.tight_layout()
    figure.savefig(body_path, dpi=110)
    plt.close(figure)
    return [zmp_path, body_path]


def _viewer_address(process, timeout: float = 60.0) -> str:
    """The address the viewer node logs at start."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and process.poll() is None:
        for line in node_output(process).splitlines():
            if "live view of robot" in line:
                return line.rsplit(" at ", 1)[-1]
        time.sleep(0.1)
    raise RuntimeError(
        f"the viewer did not start within {timeout:.0f} s:\n{stop_node(process)[-3000:]}"
    )


def run(
    robot_name: str,
    commands: list,
    out: Path,
    mcap: Path | None = None,
    view_port: int | None = None,
    physics: str = "pinocchio",
) -> int:
    """Run the demo for one robot; 0 when every command was walked without tip, slip or fall.

    view_port: also start the viewer node there (live 3D view in the browser) with the plant in
    real time, so that the walk can be watched, and keep it open after the run until Ctrl-C;
    physics: the plant's ("pinocchio" or "mujoco")."""
    robot = load_robot(robot_name)
    print_summary(robot)
    domain = os.getpid() % 150 + 30
    print(
        f"\nstarting planner and plant (robot {robot_name}, ROS domain {domain}; "
        "the first start on a machine compiles the symbolic model to C, about a minute)",
        flush=True,
    )
    real_time = "true" if view_port is not None else "false"
    processes = [
        start_node("planner", domain, "-p", f"robot:={robot_name}"),
        start_node(
            "plant",
            domain,
            "-p",
            f"robot:={robot_name}",
            "-p",
            f"real_time:={real_time}",
            "-p",
            f"physics:={physics}",
        ),
    ]
    if view_port is not None:
        processes.append(
            start_node("viewer", domain, "-p", f"robot:={robot_name}", "-p", f"port:={view_port}")
        )
        print(
            f"live 3D view: open {_viewer_address(processes[-1])} in a browser "
            "(the plant runs in real time)",
            flush=True,
        )
    client = DemoClient(domain)
    recorder = McapRecorder(client.node, mcap or out / "demo.mcap", DEMO_TOPICS)
    failures = 0
    try:
        # the recorder's own step_command subscription counts too: wait for the planner's as well
        client.wait(
            lambda: client.publisher.get_subscription_count() > 1
            and client.node.count_publishers("plant_status") > 0,
            READY_TIMEOUT,
            "the planner and plant nodes",
            processes,
        )
        header = (
            f"{'#':>2} {'length':>7} {'height':>7} {'speed':>6} | {'ok':>3} {'per':>6} "
            f"{'yh [m]':>7} {'plan margin':>11} {'meas. margin':>12} {'walked [m]':>10} "
            f"{'tip':>3} {'slip':>4} {'fall':>4}"
        )
        print("\n" + header + "\n" + "-" * len(header), flush=True)
        executed = []
        for index, (length, height, speed) in enumerate(commands, start=1):
            answered = len(client.plans)
            client.publisher.publish(StepCommand(length=length, height=height, speed=speed))
            client.wait(
                lambda: len(client.plans) > answered,
                ANSWER_TIMEOUT,
                f"the plan of command {index}",
                processes,
            )
            plan = client.plans[answered]
            row = f"{index:>2} {length:>7.3f} {height:>7.3f} {speed:>6.3f} | "
            if not plan.success:
                failures += 1
                print(row + f"{'no':>3}  {plan.reason}", flush=True)
                continue
            stamp = seconds_of(plan.execution_start)

            def summary():
                return next(
                    (
                        s
                        for s in client.status
                        if s.state in ("done", "fell", "rejected", "aborted")
                        and abs(seconds_of(s.trajectory_stamp) - stamp) < 1e-6
                    ),
                    None,
                )

            client.wait(
                lambda: summary() is not None,
                ANSWER_TIMEOUT,
                f"the plant's run of command {index}",
                processes,
            )
            done = summary()
            executed.append(plan)
            bad = done.tips + done.slips + done.falls > 0 or done.state != "done"
            failures += int(bad)
            print(
                row + f"{'yes':>3} {plan.per:>6.3f} {plan.yh:>7.4f} "
                f"{plan.min_zmp_margin * 1000:>8.1f} mm {done.min_cop_margin * 1000:>9.1f} mm "
                f"{done.distance:>10.4f} {done.tips:>3} {done.slips:>4} "
                f"{done.falls:>4}" + (f"  [{done.state}: {done.reason}]" if bad else ""),
                flush=True,
            )
        out.mkdir(parents=True, exist_ok=True)
        settle = time.monotonic() + 2.0  # the last run's samples may still be on their way
        while time.monotonic() < settle:
            client.executor.spin_once(timeout_sec=0.05)
        recorder.close()
        print(
            f"recorded {recorder.count} messages of {len(DEMO_TOPICS)} topics to "
            f"{recorder.path.resolve()}"
        )
        for path in _plot(executed, client.contacts, client.odometry, out, robot_name):
            print(f"wrote {path}")
        if view_port is not None:
            print("the live view stays open: Ctrl-C to end", flush=True)
            try:
                while all(process.poll() is None for process in processes):
                    time.sleep(0.5)
            except KeyboardInterrupt:
                pass
    finally:
        recorder.close()
        client.close()
        for process in processes:
            stop_node(process)
    return 1 if failures else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__)
    parser.add_argument(
        "--robot",
        default="default",
        choices=[*ROBOT_NAMES, "both"],
        help="a shipped robot (both: default and solo12)",
    )
    parser.add_argument(
        "--commands", type=_parse_commands, help="'length,height,speed;...' [m, m, m/s]"
    )
    parser.add_argument("--out", type=Path, default=Path("out/demo"), help="folder for the plots")
    parser.add_argument(
        "--physics",
        choices=PHYSICS,
        default="pinocchio",
        help="the plant's dynamics (plant parameter physics)",
    )
    parser.add_argument(
        "--mcap",
        type=Path,
        help="MCAP file of the run's topics [default: <out>/<robot>/demo.mcap]",
    )
    parser.add_argument(
        "--view",
        nargs="?",
        type=int,
        const=8080,
        metavar="PORT",
        help="live 3D view in the browser at http://127.0.0.1:PORT/ (default 8080): the "
        "plant runs in real time and the view stays open after the run until Ctrl-C",
    )
    args = parser.parse_args(argv)
    robots = sorted(DEFAULT_COMMANDS) if args.robot == "both" else [args.robot]
    status = 0
    for name in robots:
        mcap = args.mcap
        if mcap is not None and len(robots) > 1:
            mcap = mcap.with_name(f"{mcap.stem}_{name}{mcap.suffix}")
        commands = args.commands or demo_commands(name)
        status |= run(name, commands, args.out / name, mcap, args.view, args.physics)
    print(f"\nplots are in {args.out.resolve()}")
    return status


if __name__ == "__main__":
    sys.exit(main())
