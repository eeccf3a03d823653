"""Small logs for the batch tests: good ones (N = 401, the paper's plant), and broken ones."""

from pathlib import Path

from fid.app.commands import simulate_to_file

PIPELINE = 'alpha = 0.6\nn = 2\nm = 2\nmethods = "ls,srivc"\n'


def good_log(path: Path, seed: int, *, a1: float = 5.0) -> Path:
    """The paper's plant with a1 set, 401 samples (dt 0.05 s), multisine, noise 0.01."""
    simulate_to_file(
        path, num=[1, 2], den=[1, a1, 10], alpha=0.6, dt=0.05, duration=20.0,
        noise_std=0.01, seed=seed, input="multisine", force=True,
    )  # fmt: skip
    return path


def broken_logs(folder: Path) -> dict[str, int]:
    """Three logs fid must refuse, by run name -> the exit code expected."""
    (folder / "no_y.csv").write_text("t,u\n" + "".join(f"{i * 0.05},{i % 3}\n" for i in range(50)))
    # u constant at its rest level 0 (u = 1 from t0 would be a step test from rest: issue 10)
    (folder / "constant.csv").write_text(
        "t,u,y\n" + "".join(f"{i * 0.05},0,{i * 0.01}\n" for i in range(50))
    )
    (folder / "corrupt.parquet").write_bytes(b"PAR1 this is not a parquet file\x00\x01")
    return {"no_y": 4, "constant": 6, "corrupt": 4}


def write_pipeline(folder: Path) -> Path:
    p = folder / "fast.toml"
    p.write_text(PIPELINE)
    return p
