"""RBPF SLAM cost: time per update and memory of the maps, at 1 cm and 5 cm.

Prints, for 30 particles and the simulator's 180-beam dense scan, measured in the same run
on one core:

  baseline      one plain occupancy-grid integration of the scan (a single map, known pose):
                the floor any grid SLAM pays per scan; ratios are against it;
  full update   one *processed* RBPF update — motion sampling, hill-climbing scan match of
                every particle, improved proposal, weights, selective resampling, and the
                scan integrated into every particle's map (forced by update thresholds of
                0, so every call processes);
  per call      the average cost of ``update`` along the drive with the default thresholds
                (0.2 m / 0.25 rad): most calls only record the odometry;
  maps          bytes held by the particles' maps;
  reference     the same full update on the reference engine (``RBPF(engine="reference")``, the
                plain numpy/scipy steps of slamnav/slam/reference.py), and how many times
                slower it is (``--reference-repeats``, fewer replays: it is slow).

Targets: ≤ 30 ms per update at 1 cm and ≤ 10 ms at 5 cm.

The scans come from a scripted drive through env2 (default odometry noise), recorded once
and replayed to every filter, after a warm-up that fills the maps. Each configuration is
replayed ``--repeats`` times with the same seed (identical work) and each frame's fastest
time is kept, which filters out interference from other processes on a shared machine.
Times are the thread's CPU time by default (``--clock cpu``: equal to wall time on an idle
core, and not inflated while other processes hold the core); ``--clock wall`` measures wall
time instead.

    python bench/bench_slam.py [--steps 240] [--particles 30] [--layout env2] [--reference-repeats 1]
"""

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import cv2
import numpy as np

import slamnav  # noqa: F401
from slamnav.demos import record_drive
from slamnav.slam import RBPF
from slamnav.slam.grid import GridGeometry, OccupancyMaps, SensorModel, prepare_scan


CLOCK = time.thread_time


def pin_one_core():
    cv2.setNumThreads(1)
    if hasattr(os, "sched_setaffinity"):
        cpus = sorted(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpus[-1]})


def time_baseline(bounds, res, frames, angles, max_range, repeats):
    """Per-frame time of one plain grid integration (prepare the scan, integrate it into a
    single map at the true pose); the minimum over ``repeats`` passes."""
    times = np.full((repeats, len(frames)), np.inf)
    for rep in range(repeats):
        maps = OccupancyMaps(GridGeometry(bounds, res), 1, SensorModel(max_range=max_range))
        for k, (_, pose, r) in enumerate(frames):
            t0 = CLOCK()
            scan = prepare_scan(r, angles, maps.sensor, res)
            maps.integrate(pose[None], scan)
            times[rep, k] = CLOCK() - t0
    return times.min(axis=0)


def time_rbpf(bounds, res, n, frames, angles, max_range, warmup, repeats, engine="fast", **options):
    """Per-call time of ``RBPF.update`` along the recorded drive, the minimum over
    ``repeats`` identical (same seed) replays — the least disturbed by other processes."""
    times = np.full((repeats, len(frames)), np.inf)
    for rep in range(repeats):
        slam = RBPF(bounds=bounds, resolution=res, n_particles=n, seed=0, max_range=max_range, engine=engine,
                    **options)
        processed = []
        if engine != "fast":
            print(f"    {engine} engine, replay {rep + 1}/{repeats} of {len(frames)} frames ...", flush=True)
        for k, (odom, _, r) in enumerate(frames):
            t0 = CLOCK()
            p = slam.update(odom, r, angles)
            times[rep, k] = CLOCK() - t0
            processed.append(p)
    return slam, times.min(axis=0)[warmup:], np.array(processed)[warmup:]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--layout", default="env2")
    ap.add_argument("--steps", type=int, default=240)
    ap.add_argument("--particles", type=int, default=30)
    ap.add_argument("--warmup", type=int, default=40)
    ap.add_argument("--repeats", type=int, default=3, help="replays per configuration; each frame's minimum is kept")
    ap.add_argument("--reference-repeats", type=int, default=1,
                    help="replays of the reference engine (0: skip it)")
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                    help="the thread's CPU time (default) or wall time")
    args = ap.parse_args()
    global CLOCK
    CLOCK = time.thread_time if args.clock == "cpu" else time.perf_counter
    pin_one_core()
    env, frames, angles = record_drive(args.layout, args.steps)
    bounds, max_range = env.layout.bounds, env.config.dense_max_range
    n = args.particles
    print(f"layout {args.layout}, {len(frames)} scans of {len(angles)} beams, {n} particles, one core; "
          f"per-frame minimum over {args.repeats} replays; {args.clock} time; load average {os.getloadavg()[0]:.1f}")
    for res in (0.05, 0.01):
        g = GridGeometry(bounds, res)
        base = time_baseline(bounds, res, frames, angles, max_range, args.repeats)
        slam, full, _ = time_rbpf(bounds, res, n, frames, angles, max_range, args.warmup, args.repeats,
                                  linear_update=1e-9, angular_update=1e-9)
        _, calls, proc = time_rbpf(bounds, res, n, frames, angles, max_range, args.warmup, args.repeats)
        b = np.median(base) * 1e3
        f_med, f_mean, f_p95 = np.median(full) * 1e3, full.mean() * 1e3, np.percentile(full, 95) * 1e3
        print(f"\nresolution {res * 100:.0f} cm: {g.nx} x {g.ny} cells, {n} particles, {len(angles)} beams")
        print(f"  baseline (1 map, 1 scan integration): {b:7.3f} ms median")
        print(f"  full update (every call processed):   {f_med:7.2f} ms median, {f_mean:.2f} mean, "
              f"{f_p95:.2f} p95   = {f_med / b:.0f}x baseline   "
              f"(target <= {30 if res < 0.02 else 10} ms)")
        print(f"  per call, default thresholds:         {calls.mean() * 1e3:7.2f} ms mean over {len(calls)} calls "
              f"({proc.sum()} processed, {proc.mean() * 100:.0f}%); "
              f"processed {calls[proc].mean() * 1e3:.2f} ms, skipped {calls[~proc].mean() * 1e3:.3f} ms")
        print(f"  maps: {slam.map_bytes / 1e6:.2f} MB for {n} particles "
              f"({slam.map_bytes / n / 1e6:.3f} MB each: int16 log-odds + 2 x int8 hit offset per cell + block masks)", flush=True)
        if args.reference_repeats > 0:
            _, ref, _ = time_rbpf(bounds, res, n, frames, angles, max_range, args.warmup, args.reference_repeats,
                                  engine="reference", linear_update=1e-9, angular_update=1e-9)
            r_med = np.median(ref) * 1e3
            print(f"  reference engine, full update:        {r_med:7.1f} ms median, {ref.mean() * 1e3:.1f} mean "
                  f"= {r_med / f_med:.0f}x the fast engine", flush=True)


if __name__ == "__main__":
    main()
