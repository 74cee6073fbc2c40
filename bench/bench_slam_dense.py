"""Dense-scan SLAM accuracy: the filter on the scripted laps with fine scans, at 1 cm and 5 cm.

For each layout (env2 and the "tour" rooms by default) and seed, drives the layout's default
lap (:func:`slamnav.demos.run_slam`: pure pursuit along the waypoints, the simulator's
default odometry noise, the filter told the same noise) and prints, per configuration:

  mean / final   the filter's position error (:attr:`RBPF.pose`) along the lap, averaged over
                 the steps, and at the end (the mean over seeds, and the worst seed); between
                 processed scans the pose is the best particle moved on by the odometry, so
                 this includes the odometry's drift since the last scan;
  at scans       the same, averaged over the steps that processed a scan only (the matcher's
                 own accuracy);
  precision / recall   of the final map's occupied cells against the layout's raster, within
                 2 cm (1 cell at 5 cm, 2 cells at 1 cm; :func:`slamnav.slam.map_quality`);
  ms / scan      CPU time of the calling thread in ``RBPF.update`` per processed scan (on a
                 shared machine less inflated than wall time, though cache and core sharing
                 still show), and its ratio to a plain occupancy-grid integration of the
                 lap's scans (one map, true poses) timed in the same run right after; the
                 script prints the load average before and after.

Configurations: ``1cm-360`` (1 cm grid, 360-beam scans over the 180° field of view, as
GMapping is usually run) and ``5cm-180`` (5 cm, the simulator's 180-beam dense scan),
30 particles each; ``1cm-180`` (1 cm with the 180-beam scan, what training at 1 cm runs) on
request; ``--set KEY=VALUE`` passes an RBPF option to every configuration.

    python bench/bench_slam_dense.py [--layouts env2 tour] [--seeds 0 1 2 3 4] [--configs 1cm-360 5cm-180]
"""

import argparse
import dataclasses
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

import slamnav  # noqa: F401
from slamnav.demos import run_slam
from slamnav.sim import NavEnv, load_layout
from slamnav.slam import RBPF
from slamnav.slam.grid import GridGeometry, OccupancyMaps, SensorModel, prepare_scan

CONFIGS = {"1cm-360": (0.01, 360), "5cm-180": (0.05, 180), "1cm-180": (0.01, 180)}


def parse_set(items):
    """KEY=VALUE strings as RBPF options (VALUE a number, true/false or a word); exit 2 on a bad one."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            print(f"bench_slam_dense: --set expects KEY=VALUE, got {item!r}", file=sys.stderr)
            sys.exit(2)
        low = value.lower()
        if low in ("true", "false"):
            out[key] = low == "true"
            continue
        try:
            out[key] = int(value)
        except ValueError:
            try:
                out[key] = float(value)
            except ValueError:
                out[key] = value
    return out


class TimedRBPF(RBPF):
    """An RBPF that adds the thread's CPU time spent in :meth:`update` to ``cpu_seconds``."""

    cpu_seconds = 0.0

    def update(self, odom_pose, ranges, angles):
        t = time.thread_time()
        out = super().update(odom_pose, ranges, angles)
        self.cpu_seconds += time.thread_time() - t
        return out


def baseline_ms(run, resolution: float) -> float:
    """Mean CPU time of one plain occupancy-grid integration (one map, the true pose) of the
    lap's scans — replayed from every fourth pose of the run with a fresh simulator scan."""
    slam = run.slam
    maps = OccupancyMaps(GridGeometry(run.layout.bounds, resolution), 1, slam.maps.sensor)
    env = NavEnv(layout=run.layout.name, dense_beams=run.extra["beams"])
    env.reset(seed=0)
    angles = env.dense_lidar.angles
    times = []
    for pose in run.true[::4]:
        r = env.dense_lidar.scan(*pose, np.random.default_rng(0))
        scan = prepare_scan(r, angles, maps.sensor, resolution)
        t = time.thread_time()
        maps.integrate(pose[None], scan)
        times.append(time.thread_time() - t)
    return 1e3 * float(np.mean(times))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--layouts", nargs="+", default=["env2", "tour"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    ap.add_argument("--configs", nargs="+", default=["1cm-360", "5cm-180"], choices=list(CONFIGS))
    ap.add_argument("--particles", type=int, default=30)
    ap.add_argument("--max-steps", type=int, default=3000)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="an RBPF option for every run")
    ap.add_argument("--ray-step", type=float, default=None,
                    help="the sensor model's free-space sample spacing in cells (default 1: one a cell)")
    args = ap.parse_args()
    options = parse_set(args.set)
    try:
        RBPF((-1.0, -1.0, 1.0, 1.0), 0.05, 1, 0, **options)
        if args.ray_step is not None:
            SensorModel(ray_step=args.ray_step)
    except ValueError as e:
        print(f"bench_slam_dense: {e}", file=sys.stderr)
        sys.exit(2)
    # compile the kernels before anything is timed
    run_slam(args.layouts[0], n_particles=2, resolution=0.05, seed=0, max_steps=20, slam_options=dict(options))
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    if options or args.ray_step is not None:
        print("options:", options, "" if args.ray_step is None else f"ray_step {args.ray_step}")
    print(f"{'config':8s} {'layout':6s} {'seed':>4s} {'steps':>5s} {'scans':>5s} {'mean cm':>8s} {'final cm':>8s} "
          f"{'max cm':>7s} {'scans cm':>8s} {'prec':>5s} {'recall':>6s} {'ms/scan':>7s} {'x base':>6s}")
    table = {}
    for name in args.configs:
        res, beams = CONFIGS[name]
        tol = max(1, int(round(0.02 / res)))
        for layout in args.layouts:
            for seed in args.seeds:
                # what run_slam would build (its defaults: the simulator's odometry noise and dense range)
                slam = TimedRBPF(load_layout(layout).bounds, res, args.particles, seed, **options)
                if args.ray_step is not None:          # the scans are prepared with the maps' sensor model
                    slam.maps.sensor = dataclasses.replace(slam.maps.sensor, ray_step=args.ray_step)
                run = run_slam(layout, slam=slam, resolution=res, seed=seed, max_steps=args.max_steps,
                               env_options={"dense_beams": beams}, tolerance=tol)
                run.extra["beams"] = beams
                err = run.slam_errors[0]
                scans = int(run.processed.sum())
                ms = 1e3 * slam.cpu_seconds / scans
                base = baseline_ms(run, res)
                q = run.map_quality
                row = (float(err.mean()), float(err[-1]), float(err.max()), q.precision, q.recall, ms, ms / base,
                       float(err[run.processed].mean()))
                table.setdefault((name, layout), []).append(row)
                print(f"{name:8s} {layout:6s} {seed:4d} {len(err) - 1:5d} {scans:5d} {100 * row[0]:8.2f} "
                      f"{100 * row[1]:8.2f} {100 * row[2]:7.2f} {100 * row[7]:8.2f} {row[3]:5.3f} {row[4]:6.3f} {ms:7.2f} {row[6]:6.1f}",
                      flush=True)
    print()
    print("summary (mean over seeds; worst seed in brackets)")
    print(f"{'config':8s} {'layout':6s} {'mean cm':>14s} {'final cm':>14s} {'scans cm':>8s} {'prec':>6s} {'recall':>6s} "
          f"{'ms/scan':>8s} {'x base':>6s}")
    for (name, layout), rows in table.items():
        a = np.array(rows)
        print(f"{name:8s} {layout:6s} {100 * a[:, 0].mean():6.2f} ({100 * a[:, 0].max():5.2f}) "
              f"{100 * a[:, 1].mean():6.2f} ({100 * a[:, 1].max():5.2f}) {100 * a[:, 7].mean():8.2f} {a[:, 3].mean():6.3f} {a[:, 4].mean():6.3f} "
              f"{a[:, 5].mean():8.2f} {a[:, 6].mean():6.1f}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
