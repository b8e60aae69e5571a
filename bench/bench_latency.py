"""Control-loop latency at 500 Hz: sensor sample out of the sim bridge -> /joint_commands back.

    python3 bench/bench_latency.py [--scenario config/scenarios/balance.yaml]
                                   [--arrangements processes,processes-min,stack,one,compose-rt,compose]
                                   [--hop-seconds 5]

Runs the scenario with ``leap-launch sim`` once per arrangement (``processes``: every node its
own process over Cyclone DDS in real time; ``processes-min``: the same with only the nodes the
balance scenario needs (see launch_command); ``stack``: estimator + supervisor + controllers in one
process beside the bridge and the scenario runner; ``one``: all nodes in one process, still over
DDS in real time; ``compose-rt``: --compose --real-time, all nodes in one process passing
messages in memory, each 1 ms step run when the wall clock reaches it; ``compose``: --compose as
fast as the CPU allows, so the latency is pure compute), and prints the bridge's whole-run figures (p50/p99/max, missed periods) with each
process's CPU share. Then a DDS hop test: one process publishes an Imu at 500 Hz, another answers
each with a JointState of the same stamp; the round trip is two hops, without any control work;
with it, the CPU cost of one publish + take per message type and how late a trivial loop wakes
for 1 ms deadlines (the scheduling floor).
The machine is shared: the load average is printed before and after.
"""
import argparse
import os
import re
import subprocess
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LINE = re.compile(r"control latency over (\d+) periods: p50 ([\d.na]+) ms, p99 ([\d.na]+) ms, "
                  r"max ([\d.na]+) ms, missed (\d+) \(([\d.]+) %\), late (\d+)")
STARTED = re.compile(r"\[launch\] started (\S+) \(pid (\d+)\)")
TICKS = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            fields = fh.read().rpartition(")")[2].split()
        return (int(fields[11]) + int(fields[12])) / TICKS
    except (OSError, IndexError, ValueError):
        return None


class CpuSampler(threading.Thread):
    """Keeps the last CPU seconds seen for each started process (they are gone at the end)."""

    def __init__(self):
        super().__init__(daemon=True)
        self.pids, self.cpu, self.running = {}, {}, True

    def run(self):
        while self.running:
            for name, pid in list(self.pids.items()):
                value = cpu_seconds(pid)
                if value is not None:
                    self.cpu[name] = value
            time.sleep(0.2)


class DiagnosticsListener(threading.Thread):
    """Process arrangements: the bridge's latency status from /diagnostics (over DDS), so the
    figures can stop at the scenario's end (the shutdown, when the controllers are gone and the
    bridge still runs, would count as missed periods in its final line)."""

    def __init__(self, end_s):
        super().__init__(daemon=True)
        self.end_s, self.latest, self.running = end_s, None, True

    def run(self):
        from leap_msgs_py import msg as m
        from leap_msgs_py.qos import QoSProfile
        from leap_msgs_py.runtime import Node, init, shutdown
        ctx = init([])
        node = Node("bench_latency_listener")
        node.create_subscription(m.DiagnosticArray, "/diagnostics", self.on_diagnostics, QoSProfile(depth=10))
        while self.running:
            ctx.transport.spin_once([node], 0.1)
        node.destroy_node()
        shutdown()

    def on_diagnostics(self, arr):
        for status in arr.status:
            if status.name == "sim_bridge: control latency" and m_stamp_s(arr.header.stamp) <= self.end_s + 1e-6:
                self.latest = (m_stamp_s(arr.header.stamp), {kv.key: kv.value for kv in status.values})


def m_stamp_s(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


def scenario_duration(path):
    import yaml
    with open(os.path.join(ROOT, path)) as fh:
        return float(yaml.safe_load(fh)["duration"])


MINIMAL = ("attitude_estimator", "mode_supervisor", "balance_controller")
MINIMAL_DESCRIPTION = """
from leap_bringup import sim_launch
from leap_bringup.scenario import load

def generate_nodes():
    specs = sim_launch.build_specs(load({scenario!r}), composed=False)
    specs = [s for s in specs if s.package not in ("leap_estimation", "leap_control") or s.executable in {minimal!r}]
    readers = sim_launch.sensor_readers(specs[1:], False)
    specs[0].parameters.update(sim_launch.wait_parameters(len(specs) - 1, readers))
    return specs
"""


def launch_command(scenario, arrangement):
    """``processes-min``: every node its own process, but only the estimator, the supervisor and
    the balance controller of the stack (what the balance scenario uses): the fan-out's share."""
    cmd = [sys.executable, "-m", "leap_bringup.launch_cli"]
    if arrangement == "processes-min":
        path = os.path.join("/tmp", f"bench_latency_minimal_{os.getpid()}.py")
        with open(path, "w") as fh:
            fh.write(MINIMAL_DESCRIPTION.format(scenario=os.path.join(ROOT, scenario), minimal=MINIMAL))
        return cmd + [path]
    cmd += ["sim", "--scenario", scenario]
    return cmd + {"compose": ["--compose"], "compose-rt": ["--compose", "--real-time"]}.get(
        arrangement, ["--arrangement", arrangement])


def run_arrangement(scenario, arrangement):
    cmd = launch_command(scenario, arrangement)
    sampler = CpuSampler()
    sampler.start()
    listener = None
    if not arrangement.startswith("compose"):
        listener = DiagnosticsListener(scenario_duration(scenario))
        listener.start()
    wall = time.monotonic()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    figures, clock_start = None, None
    for line in proc.stdout:
        if "real-time pacing" in line:
            clock_start = line.strip().partition("] ")[2]
        started = STARTED.search(line)
        if started:
            sampler.pids[started.group(1)] = int(started.group(2))
        if "starting the clock" in line or "starting anyway" in line:
            clock_start = line.strip().partition("]: ")[2]
        found = LINE.search(line)
        if found:
            figures = found.groups()
    proc.wait()
    sampler.running = False
    wall = time.monotonic() - wall
    if listener is not None:
        listener.running = False
        listener.join()
        if listener.latest is not None:
            t, v = listener.latest
            clock_start = (clock_start or "") + (
                f"\n           up to t={t:.0f} s (from /diagnostics): p50 {v.get('p50_ms')} ms, p99 "
                f"{v.get('p99_ms')} ms, max {v.get('max_ms')} ms, missed {100 * float(v['missed_share']):.2f} % "
                f"of {v['periods']} periods")
    return figures, sampler.cpu, wall, clock_start, proc.returncode


def report(arrangement, figures, cpu, wall, clock_start, code):
    if figures is None:
        print(f"{arrangement:>9}: no latency line (exit {code})")
        return
    periods, p50, p99, worst, missed, share, late = figures
    print(f"{arrangement:>9}: p50 {p50} ms, p99 {p99} ms, max {worst} ms, missed {share} % "
          f"({missed} of {periods} periods), late {late}; {wall:.1f} s wall")
    if clock_start:
        print(f"           {clock_start}")
    shown = {k: v for k, v in cpu.items() if v is not None}
    if shown:
        total = sum(shown.values())
        print("           CPU s: " + ", ".join(f"{k} {v:.1f}" for k, v in sorted(shown.items(), key=lambda kv: -kv[1]))
              + f"; total {total:.1f} s = {100 * total / wall:.0f} % of one core")


ECHO = """
import sys, time
from leap_msgs_py import msg as m
from leap_msgs_py.qos import qos_profile_reliable_last, qos_profile_sensor_data
from leap_msgs_py.runtime import Node, run_node
class Echo(Node):
    def __init__(self):
        super().__init__("hop_echo")
        self.pub = self.create_publisher(m.JointState, "/hop/answer", qos_profile_reliable_last)
        self.create_subscription(m.Imu, "/hop/sample", self.on, qos_profile_sensor_data)
    def on(self, imu):
        self.pub.publish(m.JointState(header=imu.header, name=["wheel_right", "wheel_left", "leg"],
                                      effort=[0.0, 0.0, 0.0]))
sys.exit(run_node(Echo, []))
"""


def hop_test(seconds):
    """Round trip of one sample through a second process (two DDS hops), 500 Hz, with the
    bridge's LatencyMonitor."""
    from leap_msgs_py import msg as m
    from leap_msgs_py.qos import qos_profile_reliable_last, qos_profile_sensor_data
    from leap_msgs_py.runtime import Node, init, shutdown
    from leap_sim.latency import LatencyMonitor
    echo = subprocess.Popen([sys.executable, "-c", ECHO], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        ctx = init([])
        node = Node("hop_source")
        mon = LatencyMonitor()
        node.create_subscription(m.JointState, "/hop/answer",
                                 lambda c: mon.command_received(m.ns_from_stamp(c.header.stamp), time.monotonic_ns()),
                                 qos_profile_reliable_last)
        pub = node.create_publisher(m.Imu, "/hop/sample", qos_profile_sensor_data)
        pub.wait_for_subscribers(1, 20.0)
        k = [0]

        def tick():
            k[0] += 1
            mon.sample_published(k[0] * 2_000_000, time.monotonic_ns())
            pub.publish(m.Imu(header=m.Header(stamp=m.stamp_from_ns(k[0] * 2_000_000))))
        node.create_timer(0.002, tick)
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ctx.transport.spin_once([node], 0.01)
        s = mon.summary()
        print(f"DDS hop test (2 hops, no control work): p50 {s.get('p50_ms', float('nan')):.3f} ms, "
              f"p99 {s.get('p99_ms', float('nan')):.3f} ms, max {s.get('max_ms', float('nan')):.3f} ms, "
              f"missed {100 * s['missed_share']:.2f} % of {s['periods']}")
        node.destroy_node()
        shutdown()
    finally:
        echo.terminate()
        echo.wait()


def serialization_costs(n=2000):
    """CPU per publish + take, in one process, of the bridge's messages (Python CDR both ways)."""
    from leap_msgs_py import msg as m
    from leap_msgs_py.qos import qos_profile_sensor_data
    from leap_msgs_py.runtime import Node, init, shutdown
    init([])
    node = Node("bench_serialization")
    samples = {"Clock": m.Clock(), "JointState": m.JointState(name=["wheel_right", "wheel_left", "leg"],
               position=[0.1] * 3, velocity=[0.1] * 3, effort=[0.1] * 3), "Imu": m.Imu(), "Odometry": m.Odometry()}
    parts = []
    for name, message in samples.items():
        pub = node.create_publisher(type(message), f"/bench/{name}", qos_profile_sensor_data)
        sub = node.create_subscription(type(message), f"/bench/{name}", lambda _m: None, qos_profile_sensor_data)
        cpu = time.process_time()
        for _ in range(n):
            pub.publish(message)
            sub.take()
        parts.append(f"{name} {(time.process_time() - cpu) / n * 1e6:.0f} us")
    node.destroy_node()
    shutdown()
    print("DDS publish + take, one reader, CPU per message: " + ", ".join(parts))


def pacing_floor(seconds=3.0):
    """How late a trivial loop wakes up for 1 ms deadlines on this machine (the scheduling floor
    under every real-time arrangement)."""
    wall0, lateness = time.monotonic_ns(), []
    for k in range(1, int(seconds * 1000) + 1):
        lag = time.monotonic_ns() - wall0 - k * 1_000_000
        if lag < 0:
            time.sleep(-lag * 1e-9)
            lag = time.monotonic_ns() - wall0 - k * 1_000_000
        lateness.append(lag)
        sum(range(3000))                  # ~0.1 ms of work per step
    lateness.sort()
    n = len(lateness)
    print(f"pacing floor (sleep to 1 ms deadlines, {n} steps): late p50 {lateness[n // 2] / 1e6:.3f} ms, "
          f"p99 {lateness[int(0.99 * n)] / 1e6:.3f} ms, > 1 ms late {100 * sum(x > 1e6 for x in lateness) / n:.1f} %")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="config/scenarios/balance.yaml")
    ap.add_argument("--arrangements", default="processes,processes-min,stack,one,compose-rt,compose")
    ap.add_argument("--hop-seconds", type=float, default=5.0)
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} (1 min) before")
    for arrangement in args.arrangements.split(","):
        report(arrangement, *run_arrangement(args.scenario, arrangement))
    if args.hop_seconds > 0:
        pacing_floor()
        serialization_costs()
        hop_test(args.hop_seconds)
    print(f"load average {os.getloadavg()[0]:.2f} (1 min) after")


if __name__ == "__main__":
    main()
