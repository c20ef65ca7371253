"""Strict inputs: actions are integers of the right shape, weights one-dimensional, and an
integer argument out of range is a ValueError naming it, never the binding layer's
OverflowError; nothing is cast first (no 2.7 → 2, no warning). Each case runs in a fresh
interpreter with a timeout, so a case that hangs or kills the interpreter fails alone."""

import json
import subprocess
import sys

import pytest

from conftest import ROOT

TIMEOUT = 300

PRELUDE = f"""
import json
import sys
import warnings

import gymnasium as gym
import numpy as np

import promptnav

SPLITS = sys.argv[1]
MODEL = {str(ROOT / "models" / "objectnav-codebook")!r}


def make(**kw):
    return gym.make("promptnav/ObjectNav-v0", size=16, splits_dir=SPLITS, **kw).unwrapped


def make_vec(n=2, **kw):
    return gym.make_vec("promptnav/ObjectNav-v0", num_envs=n, size=16, splits_dir=SPLITS, **kw)


def outcome(call):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            call()
            raised = None
        except Exception as e:
            raised = [type(e).__name__, str(e)]
    return {{"raised": raised, "warnings": [str(w.message) for w in caught]}}
"""


def outcome(setup: str, call: str, splits: str) -> dict:
    """What `call` does after `setup`, in a fresh interpreter: the exception it raised (class
    name and message, or None) and the warnings on the way."""
    code = PRELUDE + setup + f"\nprint(json.dumps(outcome(lambda: {call})))\n"
    try:
        p = subprocess.run([sys.executable, "-c", code, splits], capture_output=True, text=True,
                           timeout=TIMEOUT, cwd=ROOT)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{call} hung for {TIMEOUT} s")
    assert p.returncode == 0, f"{call}: the interpreter died ({p.returncode}):\n{p.stderr}"
    return json.loads(p.stdout.strip().splitlines()[-1])


def refused(setup, call, splits, kind, *words):
    got = outcome(setup, call, splits)
    assert got["raised"] is not None, f"{call} was accepted"
    name, message = got["raised"]
    assert name == kind, (call, name, message)
    for w in words:
        assert w in message, (call, message)
    assert got["warnings"] == [], (call, got["warnings"])


def accepted(setup, call, splits):
    got = outcome(setup, call, splits)
    assert got["raised"] is None, (call, got["raised"])
    assert got["warnings"] == [], (call, got["warnings"])


ENV = "env = make(); env.reset(seed=0)"
VEC = "envs = make_vec(); envs.reset(seed=0)"
POLICY = ("policy = promptnav.Policy(MODEL); policy.reset(seed=0); "
          "rgb = np.zeros((64, 64, 3), np.uint8)")


@pytest.mark.parametrize("call, kind, word", [
    ("env.step(2.7)", "TypeError", "action"),
    ("env.step(True)", "TypeError", "action"),
    ("env.step(np.bool_(True))", "TypeError", "action"),
    ("env.step(float('nan'))", "TypeError", "action"),
    ("env.step(np.array([1]))", "TypeError", "action"),
    ("env.step('1')", "TypeError", "action"),
    ("env.step(6)", "ValueError", "action 6"),
    ("env.step(-1)", "ValueError", "action -1"),
    ("env.step(2**70)", "ValueError", "action"),
])
def test_a_single_envs_action_is_one_integer(splits, call, kind, word):
    refused(ENV, call, splits, kind, word)


@pytest.mark.parametrize("call", ["env.step(1)", "env.step(np.int64(1))", "env.step(np.uint8(1))",
                                  "env.step(np.array(1))"])
def test_a_single_envs_integer_actions(splits, call):
    accepted(ENV, call, splits)


@pytest.mark.parametrize("call, kind, word", [
    ("envs.step(np.array([1.0, 2.0]))", "TypeError", "actions"),
    ("envs.step([1, 2.7])", "TypeError", "actions"),
    ("envs.step(np.array([True, False]))", "TypeError", "actions"),
    ("envs.step([np.nan, 1])", "TypeError", "actions"),
    ("envs.step(np.array([[1, 2]]))", "ValueError", "actions"),
    ("envs.step(np.array([[1], [2]]))", "ValueError", "actions"),
    ("envs.step(np.array(1))", "ValueError", "actions"),
    ("envs.step(np.array([1, 2, 3]))", "ValueError", "2 envs"),
    ("envs.step(np.array([1, 9]))", "ValueError", "action 9"),
])
def test_a_vector_envs_actions_are_one_integer_per_env(splits, call, kind, word):
    refused(VEC, call, splits, kind, word)


@pytest.mark.parametrize("call", ["envs.step([1, 2])", "envs.step(np.array([1, 2], np.int32))",
                                  "envs.step(np.array([1, 2], np.uint8))"])
def test_a_vector_envs_integer_actions(splits, call):
    accepted(VEC, call, splits)


@pytest.mark.parametrize("setup, call", [
    ("", "make(weights=np.full((1, 5), 0.2))"),
    ("", "make(weights=np.full((5, 1), 0.2))"),
    (ENV, "env.reset(options={'weights': np.full((1, 5), 0.2)})"),
    (ENV, "env.reset(options={'weights': [[0.2] * 5]})"),
    (VEC, "envs.reset(options={'weights': np.full((2, 5, 1), 0.2)})"),
    (VEC, "envs.reset(options={'weights': np.full((2, 1, 5), 0.2)})"),
    (POLICY, "policy.act(rgb, goal=2, weights=np.full((5, 1), 0.2))"),
    ("", "promptnav.scalarize('objectnav', np.full((1, 5), 0.2), [0.0] * 5, 0.0)"),
])
def test_weights_are_one_dimensional(splits, setup, call):
    refused(setup, call, splits, "ValueError", "weights", "one-dimensional")


@pytest.mark.parametrize("setup, call", [
    (ENV, "env.reset(options={'weights': np.full(5, 0.2)})"),
    (VEC, "envs.reset(options={'weights': np.full((2, 5), 0.2)})"),
    (VEC, "envs.reset(options={'weights': [0.2] * 5})"),
    (POLICY, "policy.act(rgb, goal=2, weights=np.full(5, 0.2))"),
])
def test_one_dimensional_weights(splits, setup, call):
    accepted(setup, call, splits)


@pytest.mark.parametrize("setup, call, name", [
    ("", "promptnav.generate(-1)", "seed"),
    ("", "promptnav.generate(2**64)", "seed"),
    ("", "promptnav.generate(1, rooms=(-1, 3))", "rooms"),
    ("", "promptnav.generate(1, rooms=(1, 2**32))", "rooms"),
    ("", "promptnav.generate(1, index=-1)", "index"),
    ("", "promptnav.generate(1, index=2**32)", "index"),
    ("", "make(seed=-1)", "seed"),
    ("", "make(seed=2**64)", "seed"),
    (ENV, "env.reset(seed=-1)", "seed"),
    (ENV, "env.reset(seed=2**100)", "seed"),
    (ENV, "env.reset(options={'episode': 2**70})", "episode index"),
    (ENV, "env.reset(options={'episode': -1})", "episode index"),
    (VEC, "envs.reset(seed=-1)", "seed"),
    (VEC, "envs.reset(seed=[0, 2**64])", "seed"),
    ("", "make_vec(n=-1)", "num_envs"),
    ("", "make_vec(n=2**64)", "num_envs"),
    ("", "make_vec(n=0)", "num_envs"),
    (POLICY, "policy.reset(seed=-1)", "seed"),
    (POLICY, "policy.act(rgb, goal=2**70)", "goal"),
    (POLICY, "policy.act(rgb, goal=-1)", "goal"),
    ("", "promptnav.episode_seed(-1, 'x')", "run_seed"),
])
def test_an_integer_out_of_range_is_a_value_error_naming_it(splits, setup, call, name):
    refused(setup, call, splits, "ValueError", name)


@pytest.mark.parametrize("call, name", [
    ("promptnav.generate(1.5)", "seed"),
    ("promptnav.generate(True)", "seed"),
    ("promptnav.generate(1, rooms=(1.5, 3))", "rooms"),
    ("promptnav.generate(1, rooms=3)", "rooms"),
    ("promptnav.generate(1, index=0.5)", "index"),
    ("make_vec(n=2.0)", "num_envs"),
])
def test_an_integer_argument_is_not_cast(splits, call, name):
    refused("", call, splits, "TypeError", name)


def test_integer_arguments_in_range(splits):
    accepted("", "promptnav.generate(np.uint64(2**64 - 1), rooms=[np.int32(2), 3], "
                 "index=np.int64(1))", splits)
    accepted(VEC, "envs.reset(seed=2**64 - 1)", splits)
