"""The Ray engine gives the local engine's results (a local Ray with 2 CPUs; the 'cluster' extra)."""

from __future__ import annotations

from pathlib import Path

import pytest

from handsim.sweep import run_sweep
from tests.test_sweep import rows_of, sweep_file

ray = pytest.importorskip("ray", reason="Ray is the optional 'cluster' extra: pip install -e '.[cluster]'")


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="ERROR")
    yield
    ray.shutdown()


def test_ray_engine_gives_the_local_engines_rows(tmp_path: Path, local_ray) -> None:
    path = sweep_file(tmp_path, '"object.mass" = [0.2, 1.3]\n"success.min_lift" = [0.1, 0.2]', batch=2, quick=True)
    local = run_sweep(path, tmp_path / "local", show_progress=False)
    distributed = run_sweep(path, tmp_path / "ray", engine="ray", show_progress=False)
    assert distributed.exit_code == 0 and len(distributed.rows) == 4
    assert rows_of(tmp_path / "ray") == rows_of(tmp_path / "local")  # same verdicts, same metrics to the digit
    ok = [r["ok"] for r in local.rows]
    assert ok[0] and not ok[1] and not ok[3], "0.2 kg is held; the palm rises 0.12 m, short of a 0.2 m min_lift"
    assert (tmp_path / "ray" / "success.png").is_file()


def test_ray_engine_without_ray_says_what_to_install(tmp_path: Path, monkeypatch, capsys) -> None:
    import builtins

    real_import = builtins.__import__

    def no_ray(name, *a, **kw):  # noqa: ANN001, ANN002, ANN003 - as on a machine without the extra
        if name == "ray":
            raise ImportError("No module named 'ray'")
        return real_import(name, *a, **kw)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    from handsim.cli import main

    code = main(["sweep", str(sweep_file(tmp_path, '"object.mass" = [0.2]')), "--out", str(tmp_path / "o"), "--engine", "ray"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "pip install '.[cluster]'" in err[0]
    assert not (tmp_path / "o").exists()
