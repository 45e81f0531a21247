"""The ``landlab-lava`` command line.

Subcommands
-----------
demo
    Erupt lava from the crater of a synthetic volcano
    (:func:`landlab_lava.scenes.synthetic_volcano`), then write the grid
    fields to ``<output-dir>/demo.nc`` and a map to
    ``<output-dir>/demo_thickness.png``.

Errors from bad options end the program with a one-line message on stderr
and a non-zero exit status, without a traceback (``--traceback`` shows it).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

PROG = "landlab-lava"

# --- demo parameters: all of them, in one place ------------------------------
#: Simulated seconds of eruption in the demo; tune so that the demo takes
#: about one minute on a 2-core machine.
DEMO_DURATION = 240.0
#: Simulated seconds per call of ``run_one_step`` (one progress-bar tick).
DEMO_CHUNK = 5.0
#: Particle spacing (m), the one resolution knob.
DEMO_SPACING = 2.0
#: Effusion rate of the vent (m3/s of lava).
DEMO_EFFUSION_RATE = 100.0
#: Radius of the vent (m); inside the crater of the synthetic volcano (40 m).
DEMO_VENT_RADIUS = 10.0
#: Eruption temperature (degC); the demo is isothermal (``thermal=False``).
DEMO_TEMPERATURE = 1150.0
#: Lava density (kg/m3).
DEMO_DENSITY = 2500.0
#: Newtonian viscosity (Pa s), a crystal-bearing basalt.
DEMO_VISCOSITY = 1.0e4
#: Keyword arguments of :func:`landlab_lava.scenes.synthetic_volcano`.
DEMO_SCENE = {"crater_radius": 40.0, "crater_depth": 4.0}
#: Output file names inside ``--output-dir``.
DEMO_NETCDF = "demo.nc"
DEMO_MAP = "demo_thickness.png"
# -----------------------------------------------------------------------------


class CLIError(Exception):
    """An error to report to the user in one line, without a traceback."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are a single line on stderr."""

    def error(self, message):
        self.exit(2, f"{PROG}: error: {message} (see {self.prog} --help)\n")


def _positive_float(text):
    """An argparse type: a finite float > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}")
    return value


def build_parser():
    """The argument parser of the ``landlab-lava`` command.

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = _Parser(
        prog=PROG,
        description="Lava flows on Landlab grids by smoothed particle hydrodynamics.",
    )
    parser.add_argument(
        "--traceback", action="store_true", help="show the full traceback of an error"
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands.required = True

    demo = commands.add_parser(
        "demo",
        help="erupt lava on a synthetic volcano and write a netCDF file and a map",
        description=(
            "Erupt lava from the crater of a synthetic cone volcano (isothermal, "
            "Newtonian), then write the grid fields to DIR/demo.nc and a map of "
            "the lava thickness to DIR/demo_thickness.png."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    demo.add_argument(
        "--duration", type=_positive_float, default=DEMO_DURATION, metavar="SECONDS",
        help="simulated time of the eruption (s)",
    )
    demo.add_argument(
        "--spacing", type=_positive_float, default=DEMO_SPACING, metavar="METRES",
        help="particle spacing (m)",
    )
    demo.add_argument(
        "--effusion-rate", type=_positive_float, default=DEMO_EFFUSION_RATE,
        metavar="M3_PER_S", help="effusion rate of the vent (m3/s)",
    )
    demo.add_argument(
        "--output-dir", type=Path, default=Path("lava_demo"), metavar="DIR",
        help="folder for the output files (created if missing)",
    )
    demo.add_argument(
        "--no-progress", action="store_true", help="do not show the progress bar"
    )
    demo.set_defaults(func=run_demo)
    return parser


def _import_solver():
    try:
        from landlab_lava import LavaFlow, Vent
        from landlab_lava.rheology import Newtonian
    except ImportError as error:
        raise CLIError(f"the lava solver is not available ({error})") from error
    return LavaFlow, Vent, Newtonian


def _particle_steps(stats):
    if "particle_steps" in stats:
        return float(stats["particle_steps"])
    return float(stats.get("steps", 0)) * float(stats.get("n_particles", 0))


def run_demo(args, out=None):
    """Run the ``demo`` subcommand.

    Parameters
    ----------
    args : argparse.Namespace
        ``duration``, ``spacing``, ``effusion_rate``, ``output_dir`` and
        ``no_progress``.
    out : file, optional
        Where the report goes; by default ``sys.stdout``.

    Returns
    -------
    int
        The exit status, 0.
    """
    from tqdm import tqdm

    out = sys.stdout if out is None else out

    from landlab_lava.io.maps import plot_lava_map, write_fields_netcdf
    from landlab_lava.scenes import synthetic_volcano

    LavaFlow, Vent, Newtonian = _import_solver()

    grid, (vx, vy) = synthetic_volcano(**DEMO_SCENE)
    lava = LavaFlow(
        grid,
        vents=[
            Vent(
                x=vx,
                y=vy,
                effusion_rate=args.effusion_rate,
                temperature=DEMO_TEMPERATURE,
                radius=DEMO_VENT_RADIUS,
            )
        ],
        particle_spacing=args.spacing,
        density=DEMO_DENSITY,
        rheology=Newtonian(viscosity=DEMO_VISCOSITY),
        thermal=False,
    )

    output_dir = Path(args.output_dir)
    try:
        output_dir.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise CLIError(f"--output-dir: cannot create {str(output_dir)!r}: {error.strerror}") from error

    duration = float(args.duration)
    n_chunks = max(1, math.ceil(duration / DEMO_CHUNK - 1e-9))
    chunk = duration / n_chunks
    start = time.perf_counter()
    with tqdm(
        total=n_chunks,
        desc="demo",
        unit="chunk",
        disable=args.no_progress,
        dynamic_ncols=True,
    ) as bar:
        for _ in range(n_chunks):
            lava.run_one_step(chunk)
            elapsed = time.perf_counter() - start
            stats = lava.stats
            steps = stats.get("steps", 0)
            rate = steps / elapsed if elapsed > 0 else float("nan")
            bar.set_postfix(
                t=f"{lava.time:.0f}s",
                particles=stats.get("n_particles", 0),
                steps_s=f"{rate:.1f}",
            )
            bar.update(1)
    wall = time.perf_counter() - start
    stats = lava.stats

    names = [
        name
        for name, info in LavaFlow._info.items()
        if info.get("mapping", "node") == "node" and name in grid.at_node
    ]
    nc_path = write_fields_netcdf(
        grid,
        output_dir / DEMO_NETCDF,
        names,
        attrs=LavaFlow._info,
        global_attrs={
            "title": "landlab-lava demo: synthetic volcano",
            "time": float(lava.time),
            "time_units": "s",
        },
    )
    png_path = output_dir / DEMO_MAP
    plot_lava_map(
        grid,
        "lava__thickness",
        path=png_path,
        title=f"Lava thickness after {lava.time:.0f} s",
        attrs=LavaFlow._info,
    )

    particle_steps = _particle_steps(stats)
    print(f"wrote {nc_path}", file=out)
    print(f"wrote {png_path}", file=out)
    print(
        f"{stats.get('n_particles', 0)} particles, {stats.get('steps', 0)} steps, "
        f"{wall:.1f} s wall time, "
        f"{particle_steps / wall if wall > 0 else float('nan'):.0f} particle-steps/s",
        file=out,
    )
    return 0


def main(argv=None):
    """Entry point of the ``landlab-lava`` command.

    Parameters
    ----------
    argv : list of str, optional
        The arguments, without the program name; by default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit status: 0 on success, 1 on a run error, 2 on bad options.

    Examples
    --------
    >>> from landlab_lava.cli import main
    >>> main(["demo", "--spacing", "-1"])  # doctest: +SKIP
    2
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # --help, or a bad option (already reported)
        return exit_.code if isinstance(exit_.code, int) else 1
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except Exception as error:
        if args.traceback:
            raise
        known = (ValueError, CLIError, OSError) + _instability_error()
        if not isinstance(error, known):
            raise
        message = " ".join(str(error).split()) or type(error).__name__
        print(f"{PROG}: error: {message}", file=sys.stderr)
        return 2 if isinstance(error, ValueError) else 1


def _instability_error():
    try:
        from landlab_lava import LavaFlowInstabilityError
    except ImportError:
        return ()
    return (LavaFlowInstabilityError,)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
