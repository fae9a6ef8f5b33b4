"""Tests of the probes' dynamics specs (benchmarks/dynamics_spec.py) and of the envs' ``dynamics`` argument."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import pytest
from dynamics_spec import make_dynamics

import reacher_env as R


def test_a_dynamics_spec_changes_the_named_fields_of_an_entry_and_bad_ones_say_why():
    assert make_dynamics("damped") == R.DYNAMICS["damped"]
    probe = make_dynamics("unity:joint_damping=5,joint_armature=0.5")
    assert probe == dataclasses.replace(R.DYNAMICS["unity"], joint_damping=5.0, joint_armature=0.5)
    env = gym.make(R.ENV_ID, dynamics=make_dynamics("damped:joint_damping=40,angular_drag=0.05"))
    model = env.unwrapped.physics.model
    hinges = [model.joint(f"{j}_0").dofadr[0] for j in ("shoulder_x", "shoulder_y", "elbow_x", "elbow_y")]
    assert model.dof_damping[hinges].tolist() == [40.0] * 4 and env.unwrapped.physics.dynamics.angular_drag == 0.05
    assert make_dynamics("damped:speed_bound=body,hand_in_mass=1").speed_bound == "body"
    for bad, why in (("bouncy", "one of"), ("damped:damping=3", "not field=value"),
                     ("damped:joint_damping=-1", "bad value"), ("damped:speed_bound=joint", "bad value"),
                     ("damped:hand_in_mass=yes", "bad value")):
        with pytest.raises(ValueError, match=why):
            make_dynamics(bad)


def test_physx_is_an_entry_whose_hinge_terms_are_refused():
    assert make_dynamics("unity:stepping=physx") == R.DYNAMICS["physx"]
    for bad, why in (("physx:joint_damping=5", "needs joint_damping=0"), ("physx:speed_bound=hinge", "speed_bound"),
                     ("damped:stepping=physx", "needs"), ("unity:stepping=rk4", "bad value")):
        with pytest.raises(ValueError, match=why):
            make_dynamics(bad)
    with pytest.raises(ValueError, match="needs joint_damping=0"):  # refused by Dynamics itself, spec or not
        dataclasses.replace(R.DYNAMICS["physx"], joint_armature=1.0)


def test_the_envs_take_a_key_or_a_dynamics_and_refuse_a_spec():
    probe = make_dynamics("damped:joint_damping=40")
    assert gym.make(R.ENV_ID, dynamics=probe).unwrapped.physics.dynamics is probe
    assert R.ReacherVectorEnv(2, dynamics="unity").physics.dynamics is R.DYNAMICS["unity"]
    for bad in ("damped:joint_damping=40", "bouncy", 3):
        with pytest.raises(ValueError, match="one of"):
            gym.make(R.ENV_ID, dynamics=bad)
