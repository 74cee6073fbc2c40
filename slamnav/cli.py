"""The ``slamnav`` command. Sub-commands are added by the training, experiment and figure
modules as they land; for now: ``layouts`` (list / validate / draw layouts)."""

from __future__ import annotations

import argparse
import sys


def _cmd_layouts(args) -> int:
    from slamnav.sim import LayoutError, available_layouts, load_layout
    names = args.names or available_layouts()
    for name in names:
        try:
            lay = load_layout(name)
        except LayoutError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        print(f"{lay.name:8s} bounds={lay.bounds} boxes={len(lay.boxes)} cylinders={len(lay.cylinders)} "
              f"starts={len(lay.start_poses)} waypoints={len(lay.waypoints)}  ({lay.source})")
        if args.png:
            import cv2
            from slamnav.viz.scene import draw_scene
            img = draw_scene(lay, pose=lay.start_poses[0], waypoints=lay.waypoints or None)
            out = args.png if len(names) == 1 else args.png.replace(".png", f"_{lay.name}.png")
            cv2.imwrite(out, img)
            print(f"  wrote {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from slamnav import __version__
    p = argparse.ArgumentParser(prog="slamnav", description="DDPG + RBPF-SLAM navigation: "
                                "simulator, training, experiments and figures of the thesis.")
    p.add_argument("--version", action="version", version=f"slamnav {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    lp = sub.add_parser("layouts", help="list, validate and draw arena layouts")
    lp.add_argument("names", nargs="*", help="shipped layout names or .toml paths (default: all shipped)")
    lp.add_argument("--png", help="also draw each layout to this PNG path")
    lp.set_defaults(func=_cmd_layouts)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
