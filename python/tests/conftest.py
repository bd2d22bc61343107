"""Fixtures of the svrl Python tests: the command-line binaries built from
this checkout (the same dev profile as `cargo test`), the committed
models, and small Gymnasium helpers. With SVRL_REQUIRE_GYMNASIUM set (CI)
a missing gymnasium fails instead of skipping."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
ADAPTER = ROOT / "examples" / "gymnasium_adapter.py"
NAV_MODEL = ROOT / "docs" / "results" / "svm-q-seed1.bin"


def _gymnasium():
    try:
        import gymnasium  # noqa: F401
    except ImportError:
        if os.environ.get("SVRL_REQUIRE_GYMNASIUM"):
            raise
        return False
    return True


HAVE_GYM = _gymnasium()
needs_gym = pytest.mark.skipif(not HAVE_GYM, reason="python3 -m pip install gymnasium")


@pytest.fixture(scope="session")
def bins():
    """Paths of `trainer` and `firmware-sim` (built if needed; SVRL_BIN_DIR
    names a directory that has them instead)."""
    given = os.environ.get("SVRL_BIN_DIR")
    if given:
        d = pathlib.Path(given)
    else:
        subprocess.run(
            ["cargo", "build", "-q", "--bin", "trainer", "--bin", "firmware-sim"],
            cwd=ROOT,
            check=True,
        )
        d = ROOT / "target" / "debug"
    return {"trainer": str(d / "trainer"), "firmware-sim": str(d / "firmware-sim")}


def run(cmd, ok=True):
    """Runs `cmd`; its CompletedProcess (text). `ok`: must succeed."""
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if ok and p.returncode != 0:
        raise AssertionError(f"{cmd} failed ({p.returncode}): {p.stderr}")
    return p


def cli_error(p):
    """The one-line error of a failed command, without `error: `."""
    assert p.returncode != 0, p.stdout
    return p.stderr.strip().removeprefix("error: ")


@pytest.fixture(scope="session")
def cartpole_model(tmp_path_factory):
    """A CartPole-v1 model learned in process (3 trials, seed 5) and its path."""
    if not HAVE_GYM:
        pytest.skip("gymnasium is not installed")
    import gymnasium as gym
    import svrl

    env = gym.make("CartPole-v1")
    model = svrl.learn(env, trials=3, seed=5)
    path = tmp_path_factory.mktemp("cartpole") / "cartpole.bin"
    model.save(path)
    return model, path
