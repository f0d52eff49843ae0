"""``cdpr robots``, ``cdpr show``, ``cdpr ik``, ``cdpr fk``.

Each command imports what it uses only (``cdpr ik`` loads the IK kernels, not the FK solvers
or the linkage family): a one-pose command is mostly process start-up.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
import typer

from ..errors import InputError
from ..model.loading import is_linkage, library_names, load_robot
from ._common import (
    FLAG,
    ROBOT_HELP,
    JsonOpt,
    console,
    parse_numbers,
    pose_text,
    print_json,
    table,
    user_pose,
    wrench_names,
)

RobotArg = Annotated[str, typer.Argument(help=ROBOT_HELP, show_default=False)]
PoseOpt = Annotated[str, typer.Option(
    "--pose", help="Pose: positions in m, then angles in degrees (Z-Y-X Euler alpha, beta, "
    "gamma; planar: phi), comma or space separated, e.g. '0.1,0.2,0,0,0,10'.")]


def robots(json_out: JsonOpt = False) -> None:
    """List the built-in robot library."""
    names = library_names()
    linkages = library_names("p2us3")
    if json_out:
        print_json({"robots": names, "linkage_robots": linkages})
        return
    rows = []
    for name in names:
        r = load_robot(name)
        rows.append([name, r.motion.value, r.n_dof, r.n_cables,
                     "yes" if r.has_pulleys else "no", "yes" if r.underactuated else "no",
                     float(r.mass)])
    console.print(table("cdprkit robot library (`cdpr show NAME` for details and sources)",
                        ["name", "motion", "DOF", "cables", "pulleys", "under-act.", "mass (kg)"],
                        rows))
    if linkages:
        console.print("linkage robots (family p2us3, 3 prismatic actuators): "
                      + ", ".join(linkages))


def show(robot: RobotArg, json_out: JsonOpt = False) -> None:
    """Show a robot: geometry, winches, limits, bounds, source and assumptions."""
    r = load_robot(robot)
    if is_linkage(r):
        from . import _linkage

        return _linkage.show(r, json_out)
    if json_out:
        print_json({
            "name": r.name, "motion": r.motion.value, "n_dof": r.n_dof, "n_cables": r.n_cables,
            "dof_names": list(r.dof_names), "underactuated": r.underactuated,
            "anchors": r.anchors, "attachments": r.attachments,
            "pulley_radius": r.pulley_radius, "drum_radius": r.drum_radius,
            "t_min": r.t_min, "t_max": r.t_max, "mass": r.mass, "com": r.com,
            "inertia": r.inertia, "gravity": r.gravity, "lower": r.lower, "upper": r.upper,
            "home_pose": r.home_pose, "home_lengths": r.home_lengths, "metadata": r.metadata})
        return
    console.print(f"[bold]{r.name}[/]  {r.motion.value} ({r.n_dof} DOF: "
                  f"{', '.join(r.dof_names)}), {r.n_cables} cables"
                  + ("  [yellow]under-actuated[/]" if r.underactuated else ""))
    console.print(f"source: {r.metadata['source']}")
    if r.metadata.get("description"):
        console.print(r.metadata["description"])
    rows = [[name, *r.anchors[i], *r.attachments[i], float(r.pulley_radius[i]),
             float(r.drum_radius[i]), float(r.t_min[i]), float(r.t_max[i])]
            for i, name in enumerate(r.cable_names)]
    console.print(table("cables (m, N)", ["cable", "a_x", "a_y", "a_z", "b_x", "b_y", "b_z",
                                          "pulley r", "drum r", "t_min", "t_max"], rows))
    console.print(f"platform: mass {r.mass:g} kg, com {r.com.tolist()} m, "
                  f"inertia diag {np.diag(r.inertia).tolist()} kg m^2; gravity "
                  f"{r.gravity.tolist()} m/s^2")
    console.print("bounds: " + ", ".join(
        f"{n} [{lo:.4g}, {hi:.4g}]" for n, lo, hi in zip(r.dof_names, r.lower, r.upper,
                                                          strict=True)))
    for a in r.metadata.get("assumptions", []):
        console.print(f"  assumption: {a}", highlight=False)


def ik_cmd(robot: RobotArg, pose: PoseOpt, json_out: JsonOpt = False) -> None:
    """Inverse kinematics at a pose: lengths, unit vectors, structure matrix, motor angles
    (p2us3 linkage robots: actuator positions and the Jacobian)."""
    from ..kinematics.inverse import ik

    r = load_robot(robot)
    if is_linkage(r):
        from . import _linkage

        return _linkage.ik(r, pose, json_out)
    q = user_pose(r, pose)
    res = ik(r, q)
    if json_out:
        print_json({"robot": r.name, "pose": q, "lengths": res.lengths,
                    "unit_vectors": res.unit_vectors, "structure_matrix": res.structure_matrix,
                    "motor_angles": res.motor_angles})
        return
    rows = [[name, float(res.lengths[i]), *res.unit_vectors[i],
             float(np.rad2deg(res.motor_angles[i]))] for i, name in enumerate(r.cable_names)]
    console.print(table(f"IK of {r.name} at {pose_text(r, q)}",
                        ["cable", "length (m)", "u_x", "u_y", "u_z", "motor angle (deg)"], rows))
    W = res.structure_matrix
    console.print(table("structure matrix W (W t + w_ext = 0; rows: forces, then moments "
                        "about the world axes)", ["", *r.cable_names],
                        [[d, *W[k]] for k, d in enumerate(wrench_names(r))]))


def fk_cmd(
    robot: RobotArg,
    lengths: Annotated[str | None, typer.Option("--lengths", help="Cable lengths in m.")] = None,
    motor_angles: Annotated[str | None, typer.Option(
        "--motor-angles", help="Motor shaft angles in degrees (zero at the home pose).")] = None,
    guess: Annotated[str | None, typer.Option(
        "--guess", help="Initial pose (m, degrees); default: the home pose.")] = None,
    closed_form: Annotated[bool, typer.Option(
        "--closed-form", metavar=FLAG,
        help="Use the closed form (4-cable translational robots).")] = False,
    tol: Annotated[float, typer.Option(help="Convergence tolerance on lengths (m).")] = 1e-10,
    max_iter: Annotated[int, typer.Option(help="Iteration bound.")] = 100,
    joints: Annotated[str | None, typer.Option(
        "--joints", help="p2us3 linkage robots: the 3 actuator positions (m).")] = None,
    json_out: JsonOpt = False,
) -> None:
    """Forward kinematics from cable lengths or motor angles (p2us3: from --joints)."""
    from ..kinematics.forward import fk, fk_closed_form, fk_from_motor_angles, has_closed_form
    from ..kinematics.motor import lengths_from_motor_angles
    from ..kinematics.poses import as_poses, pose_from_user

    r = load_robot(robot)
    if is_linkage(r):
        from . import _linkage

        return _linkage.fk(r, joints, json_out, **{"--lengths": lengths, "--motor-angles":
                           motor_angles, "--guess": guess, "--closed-form": closed_form})
    if joints is not None:
        raise InputError(f"--joints is for p2us3 linkage robots; {r.name} is a cable robot: "
                         "give --lengths or --motor-angles")
    if (lengths is None) == (motor_angles is None):
        raise InputError("give exactly one of --lengths or --motor-angles")
    if lengths is not None:
        L = np.array(parse_numbers(lengths, "--lengths"))
    else:
        th = np.deg2rad(parse_numbers(motor_angles, "--motor-angles"))
        L = lengths_from_motor_angles(r, th)
    g = None
    if guess is not None:
        g = as_poses(r, pose_from_user(r, parse_numbers(guess, "--guess")), name="--guess",
                     check_bounds=False)
    if closed_form:
        if g is not None:
            raise InputError("--guess has no meaning with --closed-form")
        if not has_closed_form(r):
            raise InputError(f"--closed-form: robot {r.name!r} has no closed-form FK (it "
                             "needs 4 cables, point exits and translational motion); drop "
                             "--closed-form to use the numerical FK")
        res = fk_closed_form(r, L, tol=tol)
        if not np.all(np.isfinite(res.pose)):  # the spheres do not meet: no real solution
            _no_solution(r, json_out)
    else:
        res = fk(r, L, g, tol=tol, max_iter=max_iter) if motor_angles is None else \
            fk_from_motor_angles(r, th, g, tol=tol, max_iter=max_iter)
    if json_out:
        print_json({"robot": r.name, "pose": res.pose, "converged": bool(res.converged),
                    "iterations": int(res.iterations), "residual": float(res.residual),
                    "in_bounds": bool(res.in_bounds), "unique": not r.underactuated,
                    "solution": True})
        if not res.converged:
            raise typer.Exit(1)  # no answer: not converged, or outside the bounds
        return
    npos = r.motion.n_position
    shown = [float(v) for v in res.pose[:npos]] + [float(np.rad2deg(v)) for v in res.pose[npos:]]
    units = ["m"] * npos + ["deg"] * (r.n_dof - npos)
    console.print(table(f"FK of {r.name}", ["", "value", "unit"],
                        [[d, v, u] for d, v, u in zip(r.dof_names, shown, units, strict=True)]))
    status = "[green]converged[/]" if res.converged else "[bold red]NOT converged[/]"
    console.print(f"{status} after {int(res.iterations)} iterations, largest length residual "
                  f"{float(res.residual):.3g} m")
    if not res.in_bounds:
        console.print("[yellow]the solution lies outside the robot's bounds (a mirror or "
                      "spurious solution?)" + ("" if closed_form else "; try another --guess")
                      + "[/]")
    elif not res.converged:
        console.print("[yellow]inconsistent lengths (measured?): raise --tol to their "
                      "accuracy[/]")
    if r.underactuated:
        console.print("[yellow]under-actuated robot: the lengths do not determine the pose; "
                      "this is one pose with these lengths[/]")
    if not res.converged:
        raise typer.Exit(1)


def _no_solution(r: object, json_out: bool) -> None:
    """Closed-form FK whose equations have no real solution: say so, exit 1."""
    if json_out:
        print_json({"robot": getattr(r, "name", ""), "pose": None, "converged": False,
                    "iterations": 0, "residual": None, "in_bounds": False,
                    "unique": False, "solution": False})
    else:
        console.print("[bold red]no solution[/]: no real pose has these cable lengths (the "
                      "cable spheres do not intersect; are the lengths too short?)",
                      highlight=False)
    raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    """Add the kinematics commands to ``app``."""
    app.command("robots")(robots)
    app.command("show")(show)
    app.command("ik")(ik_cmd)
    app.command("fk")(fk_cmd)
