"""Study ``mazare-asmc`` (seed 003): adaptive sliding-mode control with an uncertainty
estimator against feedback linearisation on the 3-[P-2(US)] translational robot.

M. Mazare, M. Taghizadeh, Modares Mechanical Engineering 16(10), 181-190, 2016 (in Persian;
only the English abstract and the figure captions survive: no dimension, gain or number).
The abstract claims that the adaptive robust controller (approximate inverse dynamics +
estimated uncertainty + decentralised PID) tracks the planned trajectories in the presence of
model uncertainties and noise, and that, compared with feedback linearisation, it rejects
noise and compensates parameter variations; Fig. 10 shows actual against estimated
perturbations on the actuators.

Here (library robot ``p2us3``, a chosen lab-scale geometry, see ``docs/robots-rigid.md``):

* references: a helix (spiral of radius 4 cm, 2 s per lap, rising 2 cm/s about (0, 0, 0.2)
  m) and, in the full study, a point-to-point move;
* conditions: ``nominal``; ``noise`` (joint positions 20 um and rates 2 mm/s, Gaussian);
  ``parameters`` (the plant's platform gains a 0.5 kg payload and its rail friction doubles at
  one third of the run, unknown to both controllers); ``disturbance`` (a constant 5.4 N force
  on the platform during the middle of the run);
* **one tuning rule for both controllers**: every closed-loop error pole of the nominal model
  at ``-omega`` (feedback linearisation: ``kp = omega^2, kd = 2 omega``; ASMC's decentralised
  PID with the diagonal ``m_i`` of the joint mass matrix at home: ``kp = 3 m_i omega^2,
  ki = m_i omega^3, kd = 3 m_i omega``, surface slope ``lambda = omega``), and ``omega`` the
  value of a grid with the lowest nominal helix RMS error among the runs that never saturate
  an actuator. The ASMC's other settings are fixed (boundary layer 0.02 m/s, adaptation rate
  200, switching gain <= 10 N, estimator time constant 10 ms).

Rows ``trajectory, controller, condition, rmse, max_error, effort, perturbation_fit``
(m, m, N; the fit is the mean over the actuators of the correlation between the actual
perturbation of the ASMC's model, eq. (1) of :mod:`cdprkit.control.asmc`, recomputed from the
true states, and its estimate; none for feedback linearisation, which has no estimator).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..errors import SimulationError
from .common import Figure, Study, StudyResult, check_run, finite_rows, png, pyplot

NAME = "mazare-asmc"
TITLE = ("Seed 003 - adaptive sliding-mode control with uncertainty estimator vs feedback "
         "linearisation on the 3-[P-2(US)] robot (Mazare & Taghizadeh)")
RATE = 1000.0
CONDITIONS = ("nominal", "noise", "parameters", "disturbance")
CONTROLLERS = ("ASMC", "FL")
NOISE = {"lengths": 2e-5, "speeds": 2e-3}
PAYLOAD, FRICTION_SCALE = 0.5, 2.0
DISTURBANCE = [3.0, -2.0, -4.0]
ASMC_FIXED = {"phi": 0.02, "gamma": 200.0, "k_max": 10.0, "tf": 0.01, "int_max": 0.05}
RMSE_OK = 1e-3  #: m, claim 1's threshold (2.5 % of the helix radius)
FIT_OK = 0.8  #: claim 4's threshold on the perturbation fit
COLUMNS = ["trajectory", "controller", "condition", "omega", "rmse", "max_error", "effort",
           "perturbation_fit"]


def trajectories(quick: bool) -> dict[str, dict[str, Any]]:
    d = 2.0 if quick else 4.0
    out = {"helix": {"type": "spiral", "amplitude": 0.04, "period": 2.0, "z_rate": 0.02,
                     "center": [0.0, 0.0, 0.2], "duration": d}}
    if not quick:
        out["point_to_point"] = {"type": "point_to_point", "start": [0.0, 0.0, 0.15],
                                 "goal": [0.05, 0.04, 0.32], "duration": d}
    return out


def omega_grid(quick: bool) -> tuple[float, ...]:
    return (15.0, 30.0) if quick else (10.0, 20.0, 30.0, 45.0)


def controller_config(name: str, omega: float, robot: Any) -> dict[str, Any]:
    """The tuning rule: every nominal error pole at ``-omega`` (module docstring)."""
    if name == "FL":
        return {"type": "feedback_linearization", "kp": omega ** 2, "kd": 2 * omega}
    from ..dynamics.linkage import joint_model

    M = joint_model(robot, robot.home_joints, np.zeros(3))[0]
    m = np.diag(M)
    return {"type": "asmc", "kp": (3 * m * omega ** 2).tolist(), "ki": (m * omega ** 3).tolist(),
            "kd": (3 * m * omega).tolist(), "lam": omega, **ASMC_FIXED}


def scenario(traj: str, spec: dict[str, Any], ctrl: dict[str, Any], cond: str,
             duration: float) -> dict[str, Any]:
    sc: dict[str, Any] = {
        "name": f"{NAME}-{traj}-{ctrl['type']}-{cond}", "robot": "p2us3", "duration": duration,
        "control_rate": RATE, "plant": {"model": "rigid", "integrator": "rk4", "substeps": 1},
        "controller": ctrl, "trajectory": spec}
    if cond == "noise":
        sc["sensors"] = {"noise": dict(NOISE), "seed": 1}
    if cond == "parameters":  # the plant's parameters change, unknown to the controllers
        sc["plant"]["variation"] = [{"at": duration / 3, "payload": PAYLOAD,
                                     "friction_scale": FRICTION_SCALE}]
    if cond == "disturbance":
        sc["disturbance"] = {"wrench": DISTURBANCE, "start": duration / 4,
                             "stop": 3 * duration / 4}
    return sc


def _simulate(sc: dict[str, Any]) -> Any:
    from ..sim import simulate

    return simulate(sc)


def series(run: Any, prefix: str, names: tuple[str, ...]) -> np.ndarray:
    return np.stack([run[f"{prefix}{a}"] for a in names], axis=1)


def actual_perturbation(run: Any, model: Any, sc: dict[str, Any]) -> np.ndarray:
    """The perturbation ``psi`` (K, 3) N of the ASMC's model, eq. (1) of
    :mod:`cdprkit.control.asmc`: ``M q_dd + h - tau_f - tau`` with the controller's (nominal)
    model at the true states, the true joint accelerations from the plant (with the
    scenario's ``plant.variation`` and disturbance) and the applied forces."""
    from ..dynamics.linkage import forward_dynamics, friction_forces, joint_model, varied_robot
    from ..dynamics.linkage_family import variation_table
    from ..kinematics.linkage import joint_acceleration, linkage_ik
    from ..sim.scenario import scenario_from_dict

    t = run.t
    P = series(run, "", ("x", "y", "z"))
    V = series(run, "v_", ("x", "y", "z"))
    names = model.actuator_names
    F = series(run, "force_", names)
    changes = variation_table(scenario_from_dict(sc).plant.variation)
    plants = [model] + [varied_robot(model, payload=pay, friction_scale=fs)
                        for _at, pay, fs in changes]
    times = np.array([c[0] for c in changes])
    d = sc.get("disturbance")
    psi = np.empty((len(t), 3))
    for k in range(len(t)):
        pr = plants[int(np.sum(t[k] >= times - 1e-12))]
        w = np.zeros(3)
        if d is not None and d["start"] <= t[k] < d["stop"]:
            w = np.asarray(d["wrench"], float)
        pdd = forward_dynamics(pr, P[k], V[k], F[k], w)
        qdd = joint_acceleration(model, P[k], V[k], pdd)
        ik = linkage_ik(model, P[k], check=False)
        M, h, _, _ = joint_model(model, ik.joints, ik.jacobian @ V[k])
        psi[k] = M @ qdd + h - friction_forces(model, ik.jacobian @ V[k]) - F[k]
    return psi


#: N: an actual perturbation varying less than this has nothing to fit (exact model)
PSI_FLAT = 1e-6


def perturbation_fit(actual: np.ndarray, estimate: np.ndarray, t: np.ndarray,
                     skip: float = 0.1) -> float | None:
    """Mean over the actuators of the Pearson correlation of actual and estimated
    perturbation after ``skip`` s (the estimator's start-up); ``None`` when the actual
    perturbation is flat (std < :data:`PSI_FLAT` on every actuator: nothing to estimate), 0
    for an actuator whose estimate is flat."""
    sel = t >= skip
    if all(np.std(actual[sel, i]) < PSI_FLAT for i in range(actual.shape[1])):
        return None
    rs = []
    for i in range(actual.shape[1]):
        a, e = actual[sel, i], estimate[sel, i]
        if np.std(a) < PSI_FLAT or np.std(e) < 1e-12:
            rs.append(0.0)
        else:
            rs.append(float(np.corrcoef(a, e)[0, 1]))
    return float(np.mean(rs))


def reduce_run(run: Any, names: tuple[str, ...]) -> dict[str, float]:
    P = series(run, "", ("x", "y", "z"))
    R = series(run, "", ("x_ref", "y_ref", "z_ref"))
    e = np.linalg.norm(P - R, axis=1)
    F = series(run, "force_", names)
    return {"rmse": float(np.sqrt(np.mean(e ** 2))), "max_error": float(e.max()),
            "effort": float(np.sqrt(np.mean(np.sum(F ** 2, axis=1))))}


def tune(robot: Any, quick: bool) -> tuple[dict[str, float], list[dict[str, Any]]]:
    """The tuning rule on the nominal helix: ``omega`` per controller (module docstring)."""
    traj = trajectories(quick)["helix"]
    best: dict[str, float] = {}
    table: list[dict[str, Any]] = []
    for c in CONTROLLERS:
        cands = []
        for om in omega_grid(quick):
            sc = scenario("helix", traj, controller_config(c, om, robot), "nominal",
                          traj["duration"])
            run = _simulate(sc)
            ev = run.events
            ok = (run.termination.get("completed", False)
                  and ev["force_max_steps"] == 0 and ev["force_min_steps"] == 0)
            rm = reduce_run(run, robot.actuator_names)["rmse"] if ok else None
            table.append({"controller": c, "omega": om, "rmse": rm, "admissible": bool(ok)})
            if ok:
                cands.append((rm, om))
        if not cands:
            raise SimulationError(f"{NAME}: no omega of the grid runs {c} without saturating")
        best[c] = min(cands)[1]
    return best, table


def run(quick: bool = False) -> StudyResult:
    """Run the study (``quick``: the helix only, 2 s, a 2-point omega grid)."""
    from ..model import load_robot

    t0 = time.perf_counter()
    robot = load_robot("p2us3")
    names = robot.actuator_names
    best, tuning = tune(robot, quick)
    rows: list[dict[str, Any]] = []
    keep: dict[tuple[str, str], tuple[Any, np.ndarray | None]] = {}
    for traj, spec in trajectories(quick).items():
        dur = spec["duration"]
        for cond in CONDITIONS:
            for c in CONTROLLERS:
                cfg = controller_config(c, best[c], robot)
                sc = scenario(traj, spec, cfg, cond, dur)
                r = _simulate(sc)
                check_run(r, sc["name"])
                row = {"trajectory": traj, "controller": c, "condition": cond,
                       "omega": best[c], **reduce_run(r, names), "perturbation_fit": None}
                psi = None
                if c == "ASMC":
                    psi = actual_perturbation(r, robot, sc)
                    est = series(r, "ctrl_", ("psi_1", "psi_2", "psi_3"))
                    row["perturbation_fit"] = perturbation_fit(psi, est, r.t)
                rows.append(row)
                if traj == "helix":
                    keep[(c, cond)] = (r, psi)
    finite_rows(rows, NAME)
    res = StudyResult(study=NAME, title=TITLE, seed="003", quick=quick, columns=COLUMNS,
                      rows=rows, paper=[{"quantity": "no number survives (abstract and "
                                         "captions only)", "value": None, "unit": "",
                                         "source": "seed 003"}])
    res.text = comparison_text(rows)
    res.settings = {
        "robot": "p2us3 (library; geometry chosen, docs/robots-rigid.md)",
        "rate_hz": RATE, "trajectories": trajectories(quick),
        "conditions": {"noise": NOISE, "parameters": {
            "payload_kg": PAYLOAD, "friction_scale": FRICTION_SCALE,
            "at": "one third of the run"}, "disturbance": {"force_N": DISTURBANCE,
                                                          "window": "middle half"}},
        "tuning_rule": "every nominal error pole at -omega; omega = the grid value with the "
                       "lowest nominal helix RMS error among non-saturating runs",
        "omega_grid": list(omega_grid(quick)), "omega": best, "tuning": tuning,
        "asmc_fixed": ASMC_FIXED,
        "controllers": {c: controller_config(c, best[c], robot) for c in CONTROLLERS}}
    res.claims = claims(rows)
    res.figures = figures(keep, names)
    res.elapsed = time.perf_counter() - t0
    return res


def _get(rows: list[dict[str, Any]], c: str, cond: str, traj: str = "helix") -> dict[str, Any]:
    for r in rows:
        if r["controller"] == c and r["condition"] == cond and r["trajectory"] == traj:
            return r
    raise KeyError((c, cond, traj))


def claims(rows: list[dict[str, Any]]) -> list[dict[str, str]]:
    """A computed verdict per claim of the abstract (helix rows): ``{claim, verdict,
    evidence}``, verdict ``reproduced`` or ``not reproduced`` by the stated test."""
    a = {c: _get(rows, "ASMC", c) for c in CONDITIONS}
    f = {c: _get(rows, "FL", c) for c in CONDITIONS}
    mm = lambda v: f"{v * 1e3:.3g} mm"  # noqa: E731
    out: list[tuple[str, bool, str]] = []
    worst = max(a["noise"]["rmse"], a["parameters"]["rmse"])
    out.append(("The ASMC tracks the planned trajectories in the presence of model "
                "uncertainties and noise.", worst <= RMSE_OK,
                f"test: ASMC RMS error <= {mm(RMSE_OK)} under noise and under parameter "
                f"variation; measured {mm(a['noise']['rmse'])} and "
                f"{mm(a['parameters']['rmse'])}"))
    out.append(("Compared with feedback linearisation, the ASMC rejects noise.",
                a["noise"]["rmse"] < f["noise"]["rmse"],
                f"test: ASMC RMS error < FL RMS error under noise; measured "
                f"{mm(a['noise']['rmse'])} vs {mm(f['noise']['rmse'])}"))
    out.append(("Compared with feedback linearisation, the ASMC compensates parameter "
                "variations.", a["parameters"]["rmse"] < f["parameters"]["rmse"],
                f"test: ASMC RMS error < FL RMS error under the payload and friction change; "
                f"measured {mm(a['parameters']['rmse'])} vs {mm(f['parameters']['rmse'])}"))
    fits = [a["parameters"]["perturbation_fit"], a["disturbance"]["perturbation_fit"]]
    shown = ", ".join("none" if v is None else f"{v:.3f}" for v in fits)
    out.append(("The estimated uncertainty follows the actual perturbations on the actuators "
                "(time-varying parameters, external disturbance; Fig. 10).",
                all(v is not None and v >= FIT_OK for v in fits),
                f"test: perturbation fit (correlation) >= {FIT_OK} under parameter variation "
                f"and under disturbance; measured {shown}"))
    return [{"claim": c, "verdict": "reproduced" if ok else "not reproduced", "evidence": e}
            for c, ok, e in out]


def comparison_text(rows: list[dict[str, Any]]) -> list[str]:
    """Sentences computed from the rows and the verdicts."""
    text = ["Seed 003 reports no numbers; each claim of its abstract is checked by a stated "
            "test on our runs (helix reference)."]
    for c in claims(rows):
        text.append(f"{c['verdict'].capitalize()}: {c['claim']} ({c['evidence']}).")
    for cond in CONDITIONS:
        a, f = _get(rows, "ASMC", cond), _get(rows, "FL", cond)
        ratio = f["rmse"] / a["rmse"] if a["rmse"] > 0 else float("inf")
        text.append(f"{cond}: RMS error ASMC {a['rmse'] * 1e3:.3f} mm, FL "
                    f"{f['rmse'] * 1e3:.3f} mm (FL/ASMC = {ratio:.2f}); effort ASMC "
                    f"{a['effort']:.2f} N, FL {f['effort']:.2f} N.")
    return text


def figures(keep: dict[tuple[str, str], tuple[Any, np.ndarray | None]],
            names: tuple[str, ...]) -> list[Figure]:
    """Figs. 5-10 of the paper's kind, for the ``parameters`` condition (helix)."""
    plt = pyplot()
    out: list[Figure] = []
    ra, psi = keep[("ASMC", "parameters")]
    rf, _ = keep[("FL", "parameters")]
    xyz = ("x", "y", "z")
    fig, ax = plt.subplots(1, 2, figsize=(9, 4))
    for k, (i, j) in enumerate(((0, 1), (0, 2))):
        ax[k].plot(ra[f"{xyz[i]}_ref"], ra[f"{xyz[j]}_ref"], "k--", label="desired")
        ax[k].plot(ra[xyz[i]], ra[xyz[j]], label="ASMC")
        ax[k].plot(rf[xyz[i]], rf[xyz[j]], label="FL", alpha=0.7)
        ax[k].set_xlabel(f"{xyz[i]} (m)")
        ax[k].set_ylabel(f"{xyz[j]} (m)")
    ax[0].legend()
    out.append(Figure("fig5_paths", "Desired and actual paths (parameter variation)", png(fig)))
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k, a in enumerate(xyz):
        ax[k].plot(ra.t, ra[f"{a}_ref"], "k--", label="desired")
        ax[k].plot(ra.t, ra[a], label="ASMC")
        ax[k].plot(rf.t, rf[a], label="FL", alpha=0.7)
        ax[k].set_ylabel(f"{a} (m)")
    ax[0].legend()
    ax[-1].set_xlabel("t (s)")
    out.append(Figure("fig6_end_effector", "End-effector motion", png(fig)))
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k, a in enumerate(names):
        ax[k].plot(ra.t, ra[f"q_{a}"], label="ASMC")
        ax[k].plot(rf.t, rf[f"q_{a}"], label="FL", alpha=0.7)
        ax[k].set_ylabel(f"q_{a} (m)")
    ax[0].legend()
    ax[-1].set_xlabel("t (s)")
    out.append(Figure("fig7_actuators", "Actuator motion", png(fig)))
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k, a in enumerate(xyz):
        ax[k].plot(ra.t, (ra[a] - ra[f"{a}_ref"]) * 1e3, label="ASMC")
        ax[k].plot(rf.t, (rf[a] - rf[f"{a}_ref"]) * 1e3, label="FL", alpha=0.7)
        ax[k].set_ylabel(f"e_{a} (mm)")
    ax[0].legend()
    ax[-1].set_xlabel("t (s)")
    out.append(Figure("fig8_errors", "Tracking error components", png(fig)))
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k, a in enumerate(names):
        ax[k].plot(ra.t, ra[f"force_{a}"], label="ASMC")
        ax[k].plot(rf.t, rf[f"force_{a}"], label="FL", alpha=0.7)
        ax[k].set_ylabel(f"f_{a} (N)")
    ax[0].legend()
    ax[-1].set_xlabel("t (s)")
    out.append(Figure("fig9_forces", "Control signals (actuator forces)", png(fig)))
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k in range(3):
        ax[k].plot(ra.t, psi[:, k], "k", label="actual")
        ax[k].plot(ra.t, ra[f"ctrl_psi_{k + 1}"], label="estimated")
        ax[k].set_ylabel(f"psi_{names[k]} (N)")
    ax[0].legend()
    ax[-1].set_xlabel("t (s)")
    out.append(Figure("fig10_perturbations", "Actual and estimated perturbations on the "
                      "actuators (ASMC, parameter variation)", png(fig)))
    return out


STUDY = Study(NAME, TITLE, "003",
              "ASMC with perturbation estimation vs feedback linearisation on the 3-[P-2(US)] "
              "robot: nominal, noise, parameter variation, disturbance", run)
