"""The result of a simulation: named time series plus metadata."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ConfigError, UnknownNameError


def twist_names(dof: tuple[str, ...]) -> list[str]:
    """Names of the twist components: ``v_x, v_y[, v_z]`` (m/s), then the angular velocity
    about the world axes, ``w_z`` (planar) or ``w_x, w_y, w_z`` (rad/s) - not Euler rates,
    so not named after the Euler angles."""
    ang = [d for d in dof if d not in ("x", "y", "z")]
    w = {1: ["w_z"], 3: ["w_x", "w_y", "w_z"]}.get(len(ang), [f"w_{d}" for d in ang])
    return [f"v_{d}" for d in dof if d in ("x", "y", "z")] + w


def column_names(dof: tuple[str, ...], cables: tuple[str, ...], aux: tuple[str, ...],
                 family_columns: Callable[..., list[str]] | None = None) -> list[str]:
    """Column names of the record rows (see :mod:`cdprkit.sim._loop`): time, reference and
    true pose and twist (:func:`twist_names`), the plant family's columns
    (``family_columns(dof, actuators)``; default the cable robots'), the controller's aux
    signals."""
    if family_columns is None:
        from ..dynamics.cable_family import record_columns as family_columns
    tw = twist_names(dof)
    cols = ["t"] + [f"{d}_ref" for d in dof] + list(dof) + tw + [f"{v}_ref" for v in tw]
    cols += family_columns(dof, cables)
    cols += [f"ctrl_{a}" for a in aux]
    return cols


def record_groups(dof: tuple[str, ...], actuators: tuple[str, ...], columns: list[str]
                  ) -> dict[str, list[str]]:
    """The column groups a scenario's ``record`` list may name, for the record row
    ``columns`` (:func:`column_names`, then any estimate columns) of a robot with DOF ``dof``
    and actuators (cables) ``actuators``: ``pose`` (the DOF columns), ``pose_ref``,
    ``twist``, ``twist_ref``, one group per plant-family prefix (``length``, ``speed``,
    ``tension``, ``torque``, ``motor_angle``, ``motor_speed``, ``slack``, ``cmd`` for cable
    robots: ``tension`` is every ``tension_<cable>``), ``ctrl`` (the controller's aux
    signals) and ``estimate`` (an estimator's ``*_hat`` columns)."""
    tw = twist_names(dof)
    groups: dict[str, list[str]] = {"pose": list(dof), "pose_ref": [f"{d}_ref" for d in dof],
                                    "twist": tw, "twist_ref": [f"{v}_ref" for v in tw]}
    named = {"t", *dof, *groups["pose_ref"], *tw, *groups["twist_ref"]}
    for c in columns:
        if c in named:
            continue
        if c.startswith("ctrl_"):
            groups.setdefault("ctrl", []).append(c)
        elif c.endswith("_hat"):
            groups.setdefault("estimate", []).append(c)
        else:
            pre = next((c[:-len(a) - 1] for a in actuators if c.endswith(f"_{a}")), None)
            if pre:
                groups.setdefault(pre, []).append(c)
    return groups


def select_record(record: list[str] | None, columns: list[str],
                  groups: dict[str, list[str]]) -> tuple[list[str], list[int]]:
    """The columns a ``record`` list keeps, in record-row order, ``t`` always first.

    Parameters
    ----------
    record : list of str or None
        Column names and group names (:func:`record_groups`); None: every column.
    columns : list of str
        The full record row's names.
    groups : dict
        Group name -> its columns.

    Returns
    -------
    names, indices : list of str, list of int
        The kept columns and their positions in ``columns``; ``indices`` is empty when
        every column is kept.

    Raises
    ------
    ConfigError
        A name that is neither a column nor a group (the message lists the valid names).
    """
    if record is None:
        return list(columns), []
    pos = {c: i for i, c in enumerate(columns)}
    keep = {0}
    for name in record:
        cols = groups.get(name, [name] if name in pos else None)
        if cols is None:
            raise ConfigError(
                f"record: unknown column or group {name!r}; groups: {', '.join(groups)}; "
                f"columns: {', '.join(columns)}")
        keep.update(pos[c] for c in cols)
    idx = sorted(keep)
    if len(idx) == len(columns):
        return list(columns), []
    return [columns[i] for i in idx], idx


def estimate_columns(dof: tuple[str, ...]) -> list[str]:
    """Columns of an estimator's output, after the controller's aux columns: ``<dof>_hat``
    (estimated pose; m, rad) and ``v_<dof>_hat`` (estimated pose rate; m/s, rad/s)."""
    return [f"{d}_hat" for d in dof] + [f"v_{d}_hat" for d in dof]


@dataclass
class Run:
    """A simulated (or recorded) run.

    Attributes
    ----------
    columns : list of str
        Signal names: ``t`` (s), ``<dof>_ref`` and ``<dof>`` (pose; m, rad), the twist of
        the platform origin in the world frame and the reference's twist
        ``G(q_ref) q_dot_ref`` (:func:`twist_names`: ``v_x``... in m/s, then the angular
        velocity ``w_x, w_y, w_z`` about the world axes in rad/s, with ``_ref``), per
        cable ``length_``, ``speed_``, ``tension_``, ``torque_`` (motor, N m, positive
        reels in), ``motor_angle_``, ``motor_speed_``, ``slack_`` (0/1), ``cmd_`` (the
        command), and ``ctrl_<aux>``.
    data : ndarray (K, len(columns))
        One row per control period.
    metadata : dict
        ``scenario`` (resolved), ``seed``, ``versions``, ``events`` (slack onsets, slack
        cable-steps, steps above t_max / below t_min), ``termination`` (``reason``, ``time``,
        ``completed``).
    """

    columns: list[str]
    data: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise UnknownNameError(
                f"no signal {name!r} in this run; signals: {', '.join(self.columns)} (a "
                "scenario's `record` list chooses the recorded columns)") from None

    def require(self, names: list[str], what: str) -> None:
        """Raise :class:`~cdprkit.errors.UnknownNameError` naming the ``names`` this run did
        not record, which ``what`` (e.g. ``"tracking metrics"``) needs."""
        missing = [c for c in names if c not in self.columns]
        if missing:
            raise UnknownNameError(
                f"{what} need the column{'s' if len(missing) > 1 else ''} "
                f"{', '.join(missing)}, which this run did not record (add "
                f"{'them' if len(missing) > 1 else 'it'} to the scenario's `record` list)")

    def signals(self, prefix: str) -> np.ndarray:
        """Columns starting with ``prefix`` stacked as (K, k)."""
        idx = [i for i, c in enumerate(self.columns) if c.startswith(prefix)]
        return self.data[:, idx]

    @property
    def t(self) -> np.ndarray:
        return self.data[:, 0]

    @property
    def events(self) -> dict[str, Any]:
        return self.metadata.get("events", {})

    @property
    def termination(self) -> dict[str, Any]:
        return self.metadata.get("termination", {})

    def to_pandas(self) -> Any:
        import pandas as pd

        return pd.DataFrame(self.data, columns=self.columns)

    def __len__(self) -> int:
        return self.data.shape[0]
