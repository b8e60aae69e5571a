"""Microseconds per AttitudeUKF update: plain filterpy use (one fx/hx call per sigma point)
versus the specialised numeric core (leap_estimation.ukf_fast), on the same synthetic IMU data;
checks that both give the same estimates. Figures are the best of --repeats runs, wall clock and
this thread's CPU time (the CPU figure is less disturbed by other processes on a shared machine).
Run by hand: python3 bench/bench_estimator.py [--samples N]"""
import argparse
import os
import time

import numpy as np

from leap_estimation import synthetic as S
from leap_estimation.attitude_ukf import AttitudeUKF
from leap_estimation.pipeline import EstimatorPipeline
from leap_msgs_py.robot_model import RobotParams


def best_of(repeats, run, n):
    """(wall us, cpu us) per sample: the best of ``repeats`` calls of ``run()``."""
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.thread_time()
        run()
        wall.append((time.perf_counter() - t0) / n * 1e6)
        cpu.append((time.thread_time() - c0) / n * 1e6)
    return min(wall), min(cpu)


def time_filter(samples, vectorized, repeats):
    pivot = np.array([0.005, 0.0, 0.205])
    gyro, accel = samples.gyro.tolist(), samples.accel.tolist()
    filters = []

    def run():
        filt = AttitudeUKF(vectorized=vectorized)
        for k in range(len(samples.t)):
            filt.update(samples.t[k], gyro[k], accel[k], pivot_to_imu=pivot)
        filters.append(filt)
    return best_of(repeats, run, len(samples.t)), filters[-1]


def time_pipeline(samples, repeats):
    names = ["wheel_right", "wheel_left", "leg"]
    zeros = [0.0, 0.0, 0.0]

    def run():
        pipe = EstimatorPipeline(RobotParams.load())
        pipe.on_mode("balancing")
        for k in range(len(samples.t)):
            pipe.on_joint_states(samples.t[k], names, zeros, zeros, zeros)
            pipe.on_imu(samples.t[k], samples.gyro[k], samples.accel[k])
    return best_of(repeats, run, len(samples.t))


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--samples", type=int, default=2500)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    s = S.sample(S.Balancing(still=0.2), a.samples / 500.0,
                 noise=S.ImuNoise(gyro_bias=np.radians([0.5, -0.8, 0.3])), seed=0)
    load = os.getloadavg()[0]
    (plain_us, plain_cpu), plain = time_filter(s, False, a.repeats)
    (fast_us, fast_cpu), fast = time_filter(s, True, a.repeats)
    pipe_us, pipe_cpu = time_pipeline(s, a.repeats)
    dq = np.abs(plain.quaternion - fast.quaternion).max()
    db = np.abs(plain.bias - fast.bias).max()
    dp = np.abs(plain.covariance - fast.covariance).max()
    print(f"samples: {len(s.t)} (500 Hz, accel correction on {fast.accel_used} of them); "
          f"load average {load:.2f} on {os.cpu_count()} CPUs")
    print("                                          wall us    cpu us  (per update)")
    print(f"plain filterpy (per-sigma-point fx/hx): {plain_us:9.1f} {plain_cpu:9.1f}")
    print(f"specialised core (ukf_fast):            {fast_us:9.1f} {fast_cpu:9.1f}")
    print(f"speed-up: {plain_us / fast_us:.2f}x wall, {plain_cpu / fast_cpu:.2f}x cpu")
    print(f"max difference after {len(s.t)} updates: quaternion {dq:.2e}, bias {db:.2e} rad/s, "
          f"covariance {dp:.2e}")
    print(f"whole pipeline (UKF + offset observer + odometry): {pipe_us:9.1f} {pipe_cpu:9.1f} us/sample")


if __name__ == "__main__":
    main()
