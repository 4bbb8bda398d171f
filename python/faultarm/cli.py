"""The ``faultarm`` command line (click).

Exit codes: 0 on success, 2 on bad input (a one-line message naming the file, key and line,
no traceback), 1 on an unexpected failure.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import click
import numpy as np
from rich.console import Console
from rich.table import Table

from faultarm import campaign as camp
from faultarm import kinematics
from faultarm import paper as paper_mod
from faultarm.errors import DesignError, IKError, RobotFileError, ScenarioError
from faultarm.fmeca import load_fmeca
from faultarm.robot import Robot
from faultarm.scenario import Scenario, run_scenario

#: Errors that are the user's input, reported in one line with exit code 2.
USER_ERRORS = (RobotFileError, ScenarioError, IKError, DesignError, OSError, ValueError)


class _Group(click.Group):
    """Turn user errors into one line on stderr and exit code 2."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except USER_ERRORS as e:
            click.echo(f"error: {e}", err=True)
            ctx.exit(2)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="faultarm")
def main() -> None:
    """faultarm: fault-tolerant robot manipulators (dynamics with DC motors, closed loop,
    fault injection, detection and isolation, accommodation of a locked joint)."""


@main.command()
@click.option(
    "--out",
    "out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("faultarm-out"),
    show_default=True,
    help="Folder for figures, reports, arrays and summary.json.",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the sensor noise.")
def paper(out: Path, seed: int) -> None:
    """Run the whole paper on the embedded robot paper5 and write the report."""
    console = Console()
    t0 = time.perf_counter()
    with console.status("simulating the paper's scenarios on paper5 ..."):
        run = paper_mod.run_paper(seed=seed)
    with console.status("writing figures and reports ..."):
        written = paper_mod.write_outputs(run, out)
    table = Table(title="faultarm paper: paper5 (a reconstruction of Noureddine 2004's arm)")
    table.add_column("quantity")
    table.add_column("value")
    for a, b in paper_mod.summary_rows(run.summary):
        table.add_row(a, b)
    console.print(table)
    console.print(
        f"wrote {len(written)} files to {out}/ (report.html, report.md, summary.json, results.npz, figures) in {time.perf_counter() - t0:.1f} s"
    )


def _prepare_out(out: Path | None) -> None:
    """Create the output folder only once the input is known to be good."""
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)


@main.command()
@click.argument("scenario_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--out",
    "out",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Folder for the figures, results.npz and events.json.",
)
def simulate(scenario_file: Path, out: Path | None) -> None:
    """Run the scenario in SCENARIO_FILE (see faultarm/models/scenario_example.toml)."""
    console = Console()
    scen = Scenario.from_toml(scenario_file)  # validates everything before anything is written
    with console.status(f"simulating {scenario_file} ..."):
        res = run_scenario(scen)
    events = {
        "detection": None if res.detection is None else vars(res.detection),
        "isolation": None if res.isolation is None else vars(res.isolation),
        "crossings": len(res.crossings),
        "t_end_s": float(res.t[-1]) if len(res.t) else 0.0,
    }
    console.print(
        f"{scen.robot.name}: simulated {events['t_end_s']:.4f} s in {len(res.t)} recorded steps"
    )
    console.print(f"detection: {events['detection']}; isolation: {events['isolation']}")
    if out is not None:
        _prepare_out(out)
        res.to_npz(out / "results.npz")
        (out / "events.json").write_text(json.dumps(events, indent=2))
        res.plot("residuals").savefig(out / "residuals.png", dpi=110)
        res.plot("trajectories").savefig(out / "trajectories.png", dpi=110)
        if res.r_momentum is not None:
            res.plot("residuals", residual="r_momentum").savefig(out / "momentum.png", dpi=110)
        console.print(f"wrote results.npz, events.json and figures to {out}/")


@main.command()
@click.argument("spec_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=None,
    help="Rayon threads for a local run (default: the spec's).",
)
@click.option(
    "--dask",
    "dask_address",
    default=None,
    metavar="ADDRESS",
    help="Run on a Dask scheduler, e.g. tcp://host:8786 (same numbers as locally).",
)
@click.option(
    "--out",
    "out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("campaign-out"),
    show_default=True,
    help="Folder for the tables, summary.json and figures.",
)
def campaign(spec_file: Path, workers: int | None, dask_address: str | None, out: Path) -> None:
    """Run the Monte Carlo FDI campaign in SPEC_FILE (see faultarm/models/campaign_example.toml)."""
    if workers is not None and dask_address is not None:
        raise ValueError("campaign: give either --workers or --dask, not both")
    if not spec_file.exists():
        raise FileNotFoundError(f"{spec_file}: no such campaign file")
    spec = camp.load_campaign_spec(spec_file)
    if workers is not None:
        spec = replace(spec, threads=workers)
    result = camp.run_campaign(spec, dask_address=dask_address, progress=True)
    _prepare_out(out)
    result.save(out)
    for name, fig in (
        ("delays", camp.delay_figure(result)),
        ("roc", camp.roc_figure(result)),
        ("confusion", camp.confusion_figure(result)),
    ):
        fig.savefig(out / f"{name}.png", dpi=110)
    s = result.summary()
    table = Table(
        title=f"campaign {spec.name}: {len(result.runs)} runs in {result.wall_time_s:.1f} s ({result.backend})"
    )
    for col in ("fault", "joint", "P_D", "delay p95 (ms)", "isolation"):
        table.add_column(col)
    for r in result.records():
        table.add_row(
            str(r["fault_model"]), str(r["joint"]), f"{r['detection_probability']:.2f}",
            f"{1000 * r['delay_p95_s']:.1f}", f"{r['isolation_accuracy']:.2f}",
        )  # fmt: skip
    Console().print(table)
    Console().print(f"overall: {s.get('overall', '')}")
    Console().print(f"wrote tables, summary.json and figures to {out}/")


@main.command()
@click.argument("x", type=float)
@click.argument("y", type=float)
@click.argument("z", type=float)
@click.option("--pitch-deg", type=float, default=None, help="Tool pitch q2+q3+q4 (deg).")
@click.option("--yaw-deg", type=float, default=None, help="Tool yaw q5 (deg).")
@click.option(
    "--robot",
    "robot_name",
    default="paper5",
    show_default=True,
    help="Embedded robot or robot file.",
)
@click.option(
    "--lock",
    "locks",
    multiple=True,
    metavar="JOINT=DEG",
    help="Lock a joint (1-based) at an angle, e.g. --lock 3=0.",
)
@click.option(
    "--branch",
    type=click.Choice(["1", "-1", "up", "down", "any"]),
    default="1",
    show_default=True,
    help="Elbow branch (q3 sign for the paper's closed form).",
)
def ik(x, y, z, pitch_deg, yaw_deg, robot_name, locks, branch) -> None:
    """Inverse kinematics of the end-effector point X Y Z (m) with optional pitch and yaw."""
    robot = Robot.load(robot_name)
    locked = {}
    for item in locks:
        joint, _, angle = item.partition("=")
        try:
            locked[int(joint)] = math.radians(float(angle))
        except ValueError:
            raise ValueError(f"--lock {item!r}: expected JOINT=DEG, e.g. 3=0") from None
    pitch = None if pitch_deg is None else math.radians(pitch_deg)
    yaw = None if yaw_deg is None else math.radians(yaw_deg)
    br = int(branch) if branch in ("1", "-1") else branch
    if locked:
        sol = kinematics.locked_configuration(robot, [x, y, z], pitch, yaw, locked=locked)
    else:
        sol = kinematics.inverse_kinematics(robot, [x, y, z], pitch, yaw, branch=br)
    if not sol.success and not (locked and sol.position_reached):
        raise ValueError(f"ik: no solution: {sol.reason}")
    click.echo(sol.summary())


@main.command()
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["markdown", "html", "csv"]),
    default="markdown",
    show_default=True,
)
@click.option(
    "--chart",
    "chart_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="An FMECA chart file (default: the shipped one).",
)
@click.option(
    "--out",
    "out_file",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write to this file instead of the terminal.",
)
def fmeca(fmt: str, chart_path: Path | None, out_file: Path | None) -> None:
    """The FMECA chart of the arm, sorted by criticality, with its diagnostic coverage."""

    chart = load_fmeca(chart_path)
    text = {"markdown": chart.to_markdown, "html": chart.to_html, "csv": chart.to_csv}[fmt]()
    if out_file is not None:
        out_file.write_text(text)
        click.echo(f"wrote {out_file}")
    else:
        click.echo(text)


@main.group()
def robot() -> None:
    """Robot descriptions."""


@robot.command("show")
@click.argument("name_or_path", default="paper5")
@click.option(
    "--out",
    "out_file",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Save a figure of the arm (PNG).",
)
def robot_show(name_or_path: str, out_file: Path | None) -> None:
    """Parameters, limits and named configurations of a robot (embedded name or TOML path)."""
    r = Robot.load(name_or_path)
    spec = r.to_dict()
    t = Table(title=f"{r.name}: {r.n} joints ({r.source})")
    for col in (
        "joint",
        "alpha_deg",
        "d (m)",
        "theta_deg",
        "r (m)",
        "limits_deg",
        "mass (kg)",
        "N",
        "Ia N² (kg m²)",
        "N Kc K (N m/V)",
        "V max",
    ):
        t.add_column(col)
    for k, j in enumerate(spec["joints"]):
        t.add_row(
            str(k + 1), f"{j['alpha_deg']:g}", f"{j['d']:g}", f"{j['theta_deg']:g}", f"{j['r']:g}",
            f"[{j['limits_deg'][0]:g}, {j['limits_deg'][1]:g}]", f"{j['link']['mass']:g}",
            f"{j['motor']['gear_ratio']:g}", f"{r.motors.armature[k]:.4g}", f"{r.motors.torque_per_volt[k]:.4g}",
            f"{j['motor']['voltage_limit']:g}",
        )  # fmt: skip
    console = Console()
    console.print(t)
    for name, q in r.configurations.items():
        console.print(f"{name}: ({', '.join(f'{v:.2f}' for v in np.degrees(q))}) deg")
    if spec.get("description"):
        console.print(spec["description"])
    if out_file is not None:
        q = r.configurations.get("operating_point", np.zeros(r.n))
        from faultarm import plotting  # here: matplotlib's import time, for one option

        plotting.plot_arm(r, q, title=f"{r.name}").savefig(out_file, dpi=110)
        console.print(f"wrote {out_file}")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
