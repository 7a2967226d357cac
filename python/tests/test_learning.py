"""nik.dataset, nik.train and nik.Model: equal to `nik dataset`, `nik
predict`; seeds reproduce; the progress callback can stop a run."""

import subprocess

import numpy as np
import pytest

import nik


@pytest.fixture(scope="module")
def sim():
    return nik.Robot("sim")


def test_dataset_equals_the_cli(sim, nik_bin, tmp_path):
    out = tmp_path / "d.csv"
    subprocess.run([nik_bin, "dataset", "sim", "--grid", "5", "--samples", "2", "--seed", "7", "--out", str(out)],
                   check=True, capture_output=True)
    cli = nik.Dataset.load(out)
    mine = nik.dataset(sim, grid=5, samples=2, seed=7)
    assert len(mine) == 5**3 * 2 and mine.columns == cli.columns
    np.testing.assert_array_equal(mine.array, cli.array)
    # Same seed, same bits; another seed, other rows.
    np.testing.assert_array_equal(nik.dataset(sim, grid=5, samples=2, seed=7).array, mine.array)
    assert not np.array_equal(nik.dataset(sim, grid=5, samples=2, seed=8).array, mine.array)
    # Saved and read back, bit for bit.
    again = tmp_path / "again.parquet"
    mine.save(again)
    np.testing.assert_array_equal(nik.Dataset.load(again).array, mine.array)
    with pytest.raises(ValueError, match="not both"):
        nik.dataset(sim, grid=5, random=10)
    with pytest.raises(ValueError, match="eps"):
        nik.dataset(sim, grid=5, eps=-1.0)


def test_train_predict_and_metadata_equal_the_cli(sim, nik_bin, tmp_path):
    data = nik.dataset(sim, grid=8, samples=2, seed=1)
    seen = []
    model = nik.train(sim, data, epochs=3, seed=5, progress=seen.append)
    assert [r["epoch"] for r in seen] == [1, 2, 3]
    assert all(np.isfinite(r["val_mae_rad"]) for r in seen)
    path = tmp_path / "sim.nikm"
    model.save(path)
    loaded = nik.Model.load(path)
    meta = loaded.metadata
    assert meta["layer_sizes"] == [6, 128, 128, 64, 3]
    assert meta["training"]["epochs"] == 3 and meta["seed"] == 5
    assert loaded.robot.name == "sim" and loaded.target == "position" and not loaded.has_cold_start
    # predict equals `nik predict` on the same rows.
    rows = tmp_path / "rows.csv"
    data.save(rows)
    pred = tmp_path / "pred.csv"
    subprocess.run([nik_bin, "predict", str(path), "--data", str(rows), "--out", str(pred)], check=True,
                   capture_output=True)
    table = nik.Dataset  # the predictions file has extra columns: read it with csv
    import csv

    with open(pred) as f:
        cli = list(csv.DictReader(f))
    joints, err_m, err_rad = loaded.predict(data.array)
    assert err_rad is None and joints.shape == (len(data), 3)
    cli_joints = np.array([[float(r[f"q{k}_pred"]) for k in (1, 2, 3)] for r in cli])
    np.testing.assert_array_equal(joints, cli_joints)
    np.testing.assert_array_equal(err_m, np.array([float(r["err_m"]) for r in cli]))
    # The same seed trains the same network, bit for bit.
    twin = nik.train(sim, data, epochs=3, seed=5)
    np.testing.assert_array_equal(twin.predict(data.array)[0], joints)
    del table


def test_a_raising_progress_callback_stops_training(sim):
    data = nik.dataset(sim, grid=6, samples=2, seed=1)
    calls = []

    def stop_at_two(record):
        calls.append(record["epoch"])
        if record["epoch"] == 2:
            raise KeyError("enough")

    with pytest.raises(KeyError, match="enough"):
        nik.train(sim, data, epochs=50, progress=stop_at_two)
    assert calls == [1, 2]
    with pytest.raises(ValueError, match="optimizer"):
        nik.train(sim, data, optimizer="adamw")
    with pytest.raises(ValueError, match="epochs"):
        nik.train(sim, data, epochs=0)
