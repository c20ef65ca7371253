"""Fork safety: an env, a vector env, generate, render and a Policy made in a process that
forks afterwards leave the child able to make and use its own; the parent's objects whose
worker threads do not exist in the child refuse at once. Gymnasium's AsyncVectorEnv and
MO-Gymnasium's MOAsyncVectorEnv give the native vector env's steps under each start method.
Each scenario runs in its own interpreter with a timeout, so a hang fails the test instead of
stopping the suite."""

import subprocess
import sys
import textwrap

import pytest

from conftest import ROOT

METHODS = ("fork", "spawn", "forkserver")
#: a hang guard only; the scenarios take seconds
TIMEOUT = 600

PRELUDE = f"""
import multiprocessing as mp
import sys

import gymnasium as gym
import numpy as np

import promptnav

SPLITS = sys.argv[1]
MODEL = {str(ROOT / "models" / "objectnav-codebook")!r}
SIZE = 16


def make_env():
    return gym.make("promptnav/ObjectNav-v0", size=SIZE, splits_dir=SPLITS)


def make_vec(n):
    return gym.make_vec("promptnav/ObjectNav-v0", num_envs=n, size=SIZE, splits_dir=SPLITS)


def use_one_of_each():
    \"\"\"Makes and uses an env, a vector env, a house and its frame, and a policy; returns
    the env, the vector env and the policy, open.\"\"\"
    env = make_env().unwrapped
    env.reset(seed=0)
    env.step(1)
    vec = make_vec(2)
    vec.reset(seed=0)
    vec.step(np.array([1, 2]))
    house, _ = promptnav.generate(1)
    assert promptnav.render(house, size=SIZE).shape == (SIZE, SIZE, 3)
    policy = promptnav.Policy(MODEL)
    policy.reset(seed=1)
    assert 0 <= policy.act(np.zeros((64, 64, 3), np.uint8), goal=2) < 6
    return env, vec, policy
"""


def run(script: str, splits: str, tmp_path) -> None:
    """Runs `script` after the prelude as a file (spawn and forkserver children import it)."""
    path = tmp_path / "scenario.py"
    path.write_text(PRELUDE + textwrap.dedent(script))
    try:
        p = subprocess.run([sys.executable, str(path), splits], capture_output=True, text=True,
                           timeout=TIMEOUT, cwd=ROOT)
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"hung for {TIMEOUT} s; output so far:\n{e.stdout}\n{e.stderr}")
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.strip().endswith("ok"), p.stdout + p.stderr


@pytest.mark.parametrize("method", METHODS)
def test_a_child_makes_and_uses_its_own_after_the_parent_did(splits, method, tmp_path):
    run(f"""
    def child(q):
        try:
            use_one_of_each()
            q.put("made its own")
        except BaseException as e:
            q.put(repr(e))


    if __name__ == "__main__":
        parent = use_one_of_each()
        ctx = mp.get_context({method!r})
        q = ctx.Queue()
        p = ctx.Process(target=child, args=(q,))
        p.start()
        p.join({TIMEOUT})
        assert p.exitcode == 0, p.exitcode
        said = q.get(timeout=10)
        assert said == "made its own", said
        # the parent's objects still work
        parent[0].step(0)
        parent[1].step(np.array([0, 0]))
        print("ok")
    """, splits, tmp_path)


def test_the_parents_objects_refuse_in_a_forked_child_at_once(splits, tmp_path):
    run(f"""
    import os

    env, vec, policy = use_one_of_each()
    calls = {{
        "env": lambda: env.step(0),
        "env reset": lambda: env.reset(seed=1),
        "vector env": lambda: vec.step(np.array([0, 0])),
        "policy": lambda: policy.act(np.zeros((64, 64, 3), np.uint8), goal=2),
        "policy reset": lambda: policy.reset(seed=2),
    }}
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        words = []
        for name, call in calls.items():
            try:
                call()
                words.append(f"{{name}}: no error")
            except RuntimeError as e:
                said = str(e)
                if not ("fork" in said and "process" in said):
                    words.append(f"{{name}}: {{said}}")
            except BaseException as e:
                words.append(f"{{name}}: {{e!r}}")
        # closing them in the child neither hangs nor touches the parent's threads
        env.close()
        vec.close()
        os.write(w, ("\\n".join(words) or "refused").encode())
        os._exit(0)
    os.close(w)
    said = os.read(r, 1 << 16).decode()
    _, status = os.waitpid(pid, 0)
    assert said == "refused", said
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0, status
    env.step(0)
    vec.step(np.array([0, 0]))
    policy.act(np.zeros((64, 64, 3), np.uint8), goal=2)
    print("ok")
    """, splits, tmp_path)


@pytest.mark.parametrize("method", METHODS)
def test_async_vector_envs_give_the_native_steps(splits, method, tmp_path):
    run(f"""
    from gymnasium.vector import AsyncVectorEnv
    from mo_gymnasium.wrappers.vector import MOAsyncVectorEnv


    def play(envs, actions):
        obs, _ = envs.reset(seed=5)
        steps = [(obs["rgb"].copy(), obs["goal"].copy())]
        for a in actions:
            obs, rew, term, trunc, _ = envs.step(a)
            steps.append((obs["rgb"].copy(), obs["goal"].copy(), np.asarray(rew).copy(),
                          term.copy(), trunc.copy()))
        envs.close()
        return steps


    def same(a, b):
        assert len(a) == len(b)
        for t, (x, y) in enumerate(zip(a, b)):
            for u, v in zip(x, y):
                np.testing.assert_array_equal(u, v, err_msg=f"step {{t}}")


    if __name__ == "__main__":
        # Gymnasium's own AsyncVectorEnv stacks vector rewards until an autoreset step (whose
        # reward is its scalar 0): steps without End. MO-Gymnasium's plays through an End.
        plain = np.array([[0, 1], [1, 2], [2, 0], [4, 5], [0, 0]])
        through_end = np.array([[0, 1], [3, 2], [1, 0], [2, 3], [0, 1], [1, 1]])
        # the parent has made and used a native vector env before the workers start
        native = make_vec(2)
        want_plain = play(native, plain)
        want_end = play(make_vec(2), through_end)
        assert want_end[2][3][0], "env 0 ended with End"
        fns = [make_env, make_env]
        same(play(AsyncVectorEnv(fns, context={method!r}), plain), want_plain)
        same(play(MOAsyncVectorEnv(fns, context={method!r}), through_end), want_end)
        print("ok")
    """, splits, tmp_path)
