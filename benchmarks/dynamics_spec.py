"""The probes' dynamics specs: an entry of ``reacher_env.DYNAMICS`` with fields changed, written as text.

The benchmarks take ``--dynamics damped:joint_damping=40`` and record the spec as written; the envs take the
:class:`reacher_env.Dynamics` that :func:`make_dynamics` makes of it::

    env = gym.make(reacher_env.ENV_ID, dynamics=make_dynamics("damped:joint_damping=40"))
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import reacher_env as R


def make_dynamics(spec: str) -> R.Dynamics:
    """The :class:`reacher_env.Dynamics` that ``spec`` names: a key of its DYNAMICS, or a key with fields changed.

    A probe between the entries names its changes after a colon, e.g. ``"damped:joint_damping=40"`` or
    ``"unity:joint_damping=5,joint_armature=1"`` (numbers for the numeric fields, ``hinge``/``body`` for
    ``speed_bound``, ``0``/``1`` for ``hand_in_mass``, ``euler``/``physx`` for ``stepping``); every env's
    ``dynamics`` argument takes the result. With ``stepping`` ``"physx"``, the joint damping and armature
    must be 0 and the bound ``"body"`` (:class:`reacher_env.Dynamics` refuses the rest).

    Raises:
        ValueError: an unknown key or field, a value of the wrong kind, or a physx stepping with hinge terms.
    """
    if not isinstance(spec, str):
        raise ValueError(f"dynamics must be a string, one of {sorted(R.DYNAMICS)} or e.g. 'damped:joint_damping=40', "
                         f"got {spec!r}")
    base, _, changes = spec.partition(":")
    if base not in R.DYNAMICS:
        raise ValueError(f"dynamics must be one of {sorted(R.DYNAMICS)}, optionally with fields changed "
                         f"('damped:joint_damping=40'), got {spec!r}")
    fields = {f.name: f.type for f in dataclasses.fields(R.Dynamics)}
    values: dict[str, Any] = {}
    for change in filter(None, changes.split(",")):
        name, eq, text = change.partition("=")
        if name not in fields or not eq:
            raise ValueError(f"dynamics {spec!r}: {change!r} is not field=value for a field of {sorted(fields)}")
        try:
            if name == "speed_bound":
                if text not in ("hinge", "body"):
                    raise ValueError
                values[name] = text
            elif name == "stepping":
                if text not in R.STEPPINGS:
                    raise ValueError
                values[name] = text
            elif name == "hand_in_mass":
                values[name] = {"0": False, "1": True}[text]
            else:
                values[name] = float(text)
                if not (math.isfinite(values[name]) and values[name] >= 0):
                    raise ValueError
        except (KeyError, ValueError):
            raise ValueError(f"dynamics {spec!r}: bad value {text!r} for {name} (numbers >= 0; speed_bound: "
                             "hinge or body; hand_in_mass: 0 or 1; stepping: euler or physx)") from None
    try:
        return dataclasses.replace(R.DYNAMICS[base], **values)
    except ValueError as e:  # a combination that Dynamics refuses
        raise ValueError(f"dynamics {spec!r}: {e}") from None
