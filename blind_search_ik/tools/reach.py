"""``blind-search-ik reach``: a reach study from the shell (targets from a mesh, a file of
poses or a grid), its results file, heat map and summary, and ``--optimise-base``.

Exit status: 0 the study ran (whatever share it reached), 2 bad input.
"""

from __future__ import annotations

import sys

import numpy as np

from .inputs import add_robot_options


def add_parser(sub) -> None:
    """The ``reach`` subcommand's options."""
    p = sub.add_parser("reach", help="reach study: which targets of a workpiece the arm "
                       "reaches, with scores, a heat map and base placement")
    add_robot_options(p)
    tg = p.add_mutually_exclusive_group(required=True)
    tg.add_argument("--mesh", help="workpiece mesh (STL, OBJ, PLY): targets on its surface, "
                    "the tool axis against the normal; 'example': the shipped curved panel")
    tg.add_argument("--poses", help="file of poses, as for batch: .npy (k, 4, 4) or (k, 7), "
                    "or CSV rows x y z qx qy qz qw (workpiece frame)")
    tg.add_argument("--grid", nargs=9, type=float, metavar=("XLO", "YLO", "ZLO", "XHI", "YHI",
                    "ZHI", "NX", "NY", "NZ"), help="a box of positions [m] (workpiece frame) "
                    "and grid points per axis")
    p.add_argument("--points", type=int, default=500, help="mesh: points sampled (default 500)")
    p.add_argument("--sample-seed", type=int, default=0, help="mesh: sampling seed")
    p.add_argument("--rpy", nargs=3, type=float, action="append", metavar=("R", "P", "Y"),
                   help="grid: an orientation [rad] (repeat for several; default tool down)")
    p.add_argument("--workpiece", nargs=6, type=float, default=[0.0] * 6,
                   metavar=("X", "Y", "Z", "R", "P", "Y"),
                   help="the workpiece frame in the base frame [m, rad] (default identity)")
    p.add_argument("--tool-axis", nargs=3, type=float, default=[0.0, 0.0, 1.0],
                   help="the tool axis in the tip frame (default 0 0 1)")
    p.add_argument("--fixed-spin", action="store_true", help="mesh: the whole pose of each "
                   "target (default: rotation about the tool axis free, --spins tried)")
    p.add_argument("--spins", type=int, default=4, help="rotations about the tool axis tried "
                   "for a free-axis target (default 4)")
    p.add_argument("--free-axis", choices=("spins", "goal"), default="spins",
                   help="a free-axis target missed at spin 0: tried at the other spins "
                        "(default), or solved as a free_axis goal from its spin-0 answer")
    p.add_argument("--weights", nargs="+", default=None, metavar="NAME=W",
                   help="weights of the combined score (default manipulability=1 "
                        "joint_margin=1)")
    p.add_argument("--clearance", action="store_true", help="score the exact distance to "
                   "collision (the URDF's collision geometry; weight 1 unless --weights "
                   "names clearance); an answer in collision scores 0")
    p.add_argument("--obstacles", help="with --clearance: obstacle scene (YAML, base frame)")
    p.add_argument("--collision-margin", type=float, default=0.0,
                   help="with --clearance: the smallest allowed distance [m] (default 0)")
    p.add_argument("--clearance-span", type=float, default=0.05, help="with --clearance: "
                   "the clearance above the margin that scores 1 [m] (default 0.05)")
    p.add_argument("--position-only", action="store_true", help="ignore the orientation")
    p.add_argument("--restarts", type=int, default=10, help="solver restarts (default 10)")
    p.add_argument("--chunk-size", type=int, default=256, help="targets per chunk")
    p.add_argument("--workers", type=int, help="local threads (default: every core)")
    p.add_argument("--scheduler", help="Dask scheduler address: run the chunks there")
    p.add_argument("--checkpoint", help="directory of finished chunks: resume from it")
    p.add_argument("--out", required=True, help="results file (.npz)")
    p.add_argument("--heatmap", help="heat map (.png)")
    p.add_argument("--optimise-base", action="store_true", help="search the base's x, y, yaw")
    p.add_argument("--base-bounds", nargs=6, type=float, metavar=("XLO", "XHI", "YLO", "YHI",
                   "YAWLO", "YAWHI"), help="bounds of the base search [m, m, rad]")
    p.add_argument("--base-grid", nargs=3, type=int, default=[5, 5, 4],
                   metavar=("NX", "NY", "NYAW"), help="grid points per axis (default 5 5 4)")
    p.add_argument("--base-refine", type=int, default=2, help="finer grids (default 2)")
    p.add_argument("--base-targets", type=int, help="targets per placement evaluated "
                   "(default all)")


def targets_of(args):
    """The study's targets in the base frame, from ``--mesh``, ``--poses`` or ``--grid``."""
    from ..core import kinematics as kin
    from ..core.reach import Targets, from_grid, from_mesh
    from .inputs import poses_to_transforms, read_array

    W = kin.make_transform(kin.rpy_to_matrix(args.workpiece[3:]), args.workpiece[:3])
    if args.mesh is not None:
        from ..core.reach.workpieces import PANEL

        return from_mesh(PANEL if args.mesh == "example" else args.mesh, args.points, W, args.sample_seed, args.tool_axis,
                         "pose" if args.fixed_spin else "free_axis")
    if args.poses is not None:
        return Targets(W @ poses_to_transforms(read_array(args.poses)), "pose",
                       args.tool_axis)
    g = args.grid
    if any(c != int(c) or c < 1 for c in g[6:]):
        raise ValueError(f"--grid: NX NY NZ must be integers >= 1, got {g[6:]}")
    rpys = args.rpy or [[np.pi, 0.0, 0.0]]
    return from_grid(g[:3], g[3:6], [int(c) for c in g[6:]],
                     [kin.rpy_to_matrix(r) for r in rpys], W)


def parse_weights(items) -> dict | None:
    """``["name=w", ...]`` -> ``{name: w}``."""
    if items is None:
        return None
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            out[name] = float(value)
        except ValueError:
            sep = ""
        if not sep:
            raise ValueError(f"--weights: expected NAME=NUMBER, got {item!r}")
    return out


def clearance_of(args, chain):
    """The ``ClearanceSpec`` of ``--clearance`` (None without it)."""
    from ..core.reach import clearance_spec
    from ..core.robots import robot_path

    if not args.clearance:
        for flag, value, default in (("--obstacles", args.obstacles, None),
                                     ("--collision-margin", args.collision_margin, 0.0),
                                     ("--clearance-span", args.clearance_span, 0.05)):
            if value != default:
                raise ValueError(f"{flag} needs --clearance")
        return None
    urdf = robot_path(args.robot) if args.robot is not None else args.urdf
    try:
        return clearance_spec(chain, urdf, args.obstacles or (), args.collision_margin,
                              args.clearance_span)
    except ValueError as exc:
        raise ValueError(f"--clearance: {exc}") from exc


def progress_printer(stream, width: int = 30):
    """``progress(done, total)`` for a study: one bar on a single line, redrawn, when
    ``stream`` is a terminal; one ``# chunk i of N`` line per chunk otherwise (logs)."""
    tty = bool(getattr(stream, "isatty", lambda: False)())

    def progress(done, total):
        if not tty:
            print(f"# chunk {done} of {total}", file=stream, flush=True)
            return
        full, end = width * done // max(total, 1), "\n" if done >= total else ""
        stream.write(f"\r[{'#' * full}{'.' * (width - full)}] {done}/{total} chunks{end}")
        stream.flush()

    return progress


def run(args) -> int:
    """Run the study (and the base search) the options describe."""
    from ..core.reach import ReachStudy, study_config
    from .inputs import load_chain_of

    try:
        chain = load_chain_of(args)
        targets = targets_of(args)
        study = ReachStudy(chain, study_config(position_only=args.position_only,
                                               restarts=args.restarts),
                           parse_weights(args.weights), chunk_size=args.chunk_size,
                           spins=args.spins,
                           free_axis_goal=args.free_axis == "goal",
                           clearance=clearance_of(args, chain))
        if args.optimise_base and args.base_bounds is None:
            raise ValueError("--optimise-base needs --base-bounds XLO XHI YLO YHI YAWLO YAWHI")
        if args.checkpoint is not None and args.optimise_base:
            raise ValueError("--checkpoint is for one study, not with --optimise-base")
    except (ValueError, OSError) as exc:
        print(f"blind-search-ik: error: {exc}", file=sys.stderr)
        return 2

    try:
        return _study(args, chain, study, targets, progress_printer(sys.stderr))
    except (OSError, TimeoutError) as exc:  # a scheduler that does not answer, a file
        print(f"blind-search-ik: error: {exc}", file=sys.stderr)
        return 2


def _study(args, chain, study, targets, progress) -> int:
    """The study (or the base search) and its outputs."""
    from ..core.reach import summary
    from ..core.reach.heatmap import heat_map
    from ..core.reach.placement import optimise_base

    run_args = {"scheduler": args.scheduler, "workers": args.workers}
    if args.optimise_base:
        b = args.base_bounds
        best = optimise_base(study, targets, [b[0:2], b[2:4], b[4:6]], args.base_grid,
                             args.base_refine, args.base_targets, **run_args)
        result = best.result
        print(f"# best base placement x {best.xyyaw[0]:+.4f} m, y {best.xyyaw[1]:+.4f} m, "
              f"yaw {best.xyyaw[2]:+.4f} rad: mean score {best.fitness:.4f}, reached "
              f"{100 * best.reached:.1f} % ({len(best.history)} placements evaluated)")
    else:
        result = study.run(targets, checkpoint=args.checkpoint, progress=progress, **run_args)
    result.save(args.out)
    print(summary(result))
    print(f"# wrote {args.out}")
    if args.heatmap:
        heat_map(result, chain, args.heatmap)
        print(f"# wrote {args.heatmap}")
    return 0
