"""svrl.Model: loading (every check of svrl-core, with the command line's
message), properties, decisions and their errors, saving."""

import pickle

import numpy as np
import pytest

import svrl
from conftest import NAV_MODEL, cli_error, run


def nav():
    return svrl.Model.load(NAV_MODEL)


def test_a_committed_model_loads_with_its_properties():
    m = nav()
    assert (m.world, m.dim, m.n_actions) == ("navigation", 4, 4)
    assert m.observation_names == ["d1", "th1", "d2", "th2"]
    assert m.action_names == ["advance", "retreat", "left", "right"]
    assert m.size == len(m.bytes) == len(m) == NAV_MODEL.stat().st_size
    assert bytes(m) == NAV_MODEL.read_bytes()
    assert m.encoding == "f32" and m.quantization is None
    assert m.method == "svm-q" and m.learn_seed == 1
    assert sum(m.support_vectors) > 0 and m.distinct_support_vectors > 0
    assert "navigation" in repr(m)


def test_from_bytes_equality_and_pickle():
    m = nav()
    m2 = svrl.Model.from_bytes(NAV_MODEL.read_bytes())
    assert m == m2 and hash(m) == hash(m2)
    assert pickle.loads(pickle.dumps(m)) == m


def corruptions(data):
    """Damaged copies of a model file, each refused by a different check."""
    crc = bytearray(data)
    crc[100] ^= 1
    version = bytearray(data)
    version[4] = 99
    magic = bytearray(data)
    magic[0] = ord("X")
    flags = bytearray(data)
    flags[6] |= 0x80
    length = bytearray(data)
    length[8] ^= 0x10
    return {
        "too short": data[:10],
        "empty": b"",
        "magic": bytes(magic),
        "version": bytes(version),
        "flags": bytes(flags),
        "crc": bytes(crc),
        "truncated": data[:-7],
        "trailing": data + b"\0",
        "length": bytes(length),
    }


@pytest.mark.parametrize("kind", list(corruptions(b"\0" * 200)))
def test_every_check_is_a_model_error_with_the_clis_message(kind, tmp_path, bins):
    bad = corruptions(NAV_MODEL.read_bytes())[kind]
    path = tmp_path / "bad.bin"
    path.write_bytes(bad)
    with pytest.raises(svrl.ModelError) as e:
        svrl.Model.load(path)
    assert isinstance(e.value, ValueError) and isinstance(e.value, svrl.SvrlError)
    expected = cli_error(run([bins["trainer"], "inspect", str(path)], ok=False))
    assert str(e.value) == expected
    with pytest.raises(svrl.ModelError) as e2:
        svrl.Model.from_bytes(bad)
    assert str(e.value).endswith(": " + str(e2.value))


def test_a_missing_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="cannot read"):
        svrl.Model.load(tmp_path / "none.bin")


def test_save_is_atomic_and_round_trips(tmp_path):
    m = nav()
    path = tmp_path / "m.bin"
    path.write_bytes(b"old")
    m.save(path)
    assert path.read_bytes() == NAV_MODEL.read_bytes()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".svrl-")]
    with pytest.raises(OSError, match="cannot write"):
        m.save(tmp_path / "no-such-dir" / "m.bin")
    with pytest.raises(OSError, match="is a directory"):
        m.save(tmp_path)


def test_predict_has_sb3s_shapes_and_agrees_with_act_and_the_values():
    m = nav()
    rng = np.random.default_rng(1)
    x = rng.uniform(-2, 2, size=(50, 4)).astype(np.float32)
    actions, state = m.predict(x)
    assert state is None and actions.dtype == np.int64 and actions.shape == (50,)
    values = m.decision_values(x)
    assert values.dtype == np.float32 and values.shape == (50, 4)
    assert (actions == values.argmax(axis=1)).all()
    a, s = m.predict(x[0], state="kept", episode_start=np.array([True]))
    assert a.shape == () and a.dtype == np.int64 and int(a) == actions[0] and s == "kept"
    assert m.act(x[0]) == actions[0] and isinstance(m.act(x[0]), int)
    assert (m.act(x) == actions).all()
    assert m.decision_values(x[3]).tolist() == values[3].tolist()
    # float64 and lists are rounded to f32 as numpy rounds them.
    x64 = rng.uniform(-2, 2, size=(20, 4))
    assert (m.decision_values(x64) == m.decision_values(x64.astype(np.float32))).all()
    assert m.decision_values(x64[0].tolist()).tolist() == m.decision_values(x64[0]).tolist()
    # A batch of none, and a non-contiguous batch.
    assert m.predict(np.zeros((0, 4), np.float32))[0].shape == (0,)
    wide = np.asfortranarray(x)
    assert (m.predict(wide)[0] == actions).all()
    assert (m.predict(x[::2])[0] == actions[::2]).all()


@pytest.mark.parametrize(
    "obs, match",
    [
        (np.zeros(3, np.float32), r"shape \(3,\)"),
        (np.zeros((2, 3)), r"shape \(2, 3\)"),
        (np.zeros((2, 2, 4)), r"shape \(2, 2, 4\)"),
        (np.float32(1.0), r"shape \(\)"),
        (np.array([0.1, np.nan, 0.2, 0.3], np.float32), "component 1"),
        (np.array([0.1, 0.2, np.inf, 0.3]), "component 2"),
        (np.array([[0, 0, 0, 0], [0, 0, 0, 2e6]], np.float32), "row 1: .*component 3"),
        (["a", "b", "c", "d"], "not an array of numbers"),
    ],
)
def test_bad_observations_are_observation_errors(obs, match):
    m = nav()
    for call in (m.predict, m.decision_values, m.act):
        with pytest.raises(svrl.ObservationError, match=match):
            call(obs)


def test_the_epsilon_greedy_rule_is_seeded():
    m = nav()
    x = np.random.default_rng(2).uniform(-2, 2, size=(400, 4)).astype(np.float32)
    greedy = m.act(x)
    m.seed(7)
    a = m.act(x, deterministic=False)
    m.seed(7)
    b = np.array([m.act(row, deterministic=False) for row in x])
    assert (a == b).all()
    differ = (a != greedy).mean()
    assert 0 < differ < 0.2
    m.epsilon = 0.0
    assert (m.act(x, deterministic=False) == greedy).all()
    with pytest.raises(ValueError, match="epsilon"):
        m.epsilon = 1.5
    assert m.epsilon == 0.0
    assert svrl.Model.load(NAV_MODEL, seed=7).epsilon == svrl.RECOMMENDED_EPSILON
