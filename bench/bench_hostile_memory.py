"""The planner node's memory under a hostile command stream.

Starts the installed ``planner`` node (``ros.node_processes.start_node``) on a private ROS
domain and sends, pass after pass, a stream that a fuzzer would: valid commands whose steps span
every step-duration class (0.3 .. 9 s: each class builds its own NLP), infeasible ones (a long,
high stride, fast: the speed search builds its NLP too) and out-of-range ones (negative, NaN,
zero, huge).  One command at a time, each waited for (at most --timeout s); the node's VmRSS is
read after each answer.  Printed: a table per pass (commands sent, answered, lost, RSS now and
peak RSS [MB]).  The planner keeps at most planning.planner.NLP_CACHE_CLASSES NLPs per mode.

    scripts/with_env.sh python bench/bench_hostile_memory.py [--passes 3] [--timeout 120]
"""

from __future__ import annotations

import argparse
import os
import time

from quad_gait_planner.evaluation.command_streams import hostile_stream
from quad_gait_planner.ros.bench_client import BenchClient
from quad_gait_planner.ros.node_processes import start_node, stop_node
from quad_gait_planner.ros.soak import rss_mb


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--passes", type=int, default=3)
    parser.add_argument("--timeout", type=float, default=120.0, help="per command [s]")
    parser.add_argument("--verbose", action="store_true", help="a line per command")
    parser.add_argument("--domain", type=int, default=(os.getpid() % 100) + 100)
    args = parser.parse_args()
    process = start_node("planner", args.domain, "-p", "queue_length:=100")
    bench = BenchClient(args.domain, [process], name="hostile_memory_client")
    sent = answered = lost = 0
    peak = 0.0
    started = time.monotonic()
    try:
        bench.wait(
            lambda: bench.publisher.get_subscription_count() > 0
            and bench.node.count_publishers("gait_plan") > 0,
            300,
            "the planner node",
        )
        start_rss = rss_mb(process.pid)
        peak = start_rss
        print(f"planner up: RSS {start_rss:.0f} MB")
        print(" pass  sent  answered  lost  rejected  RSS [MB]  peak RSS [MB]  elapsed [s]")
        for index in range(1, args.passes + 1):
            rejected = 0
            for kind, command in hostile_stream():
                before = len(bench.plans)
                bench.send(command)
                sent += 1
                try:
                    bench.wait(lambda: len(bench.plans) > before, args.timeout, "a GaitPlan")
                except TimeoutError:
                    lost += 1
                    continue
                answered += len(bench.plans) - before
                rejected += sum(not plan.success for plan in bench.plans[before:])
                peak = max(peak, rss_mb(process.pid))
                if args.verbose:
                    plan = bench.plans[-1]
                    print(f"  {kind:12s} {command} {plan.success} {rss_mb(process.pid):.0f} MB")
            print(
                f"{index:5d} {sent:5d} {answered:9d} {lost:5d} {rejected:9d} "
                f"{rss_mb(process.pid):9.0f} {peak:14.0f} {time.monotonic() - started:12.0f}",
                flush=True,
            )
    finally:
        bench.close()
        stop_node(process)
    print(f"{sent} sent, {answered} answered, {lost} lost; peak RSS {peak:.0f} MB")


if __name__ == "__main__":
    main()
