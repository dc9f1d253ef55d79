"""Every variable of every netCDF file the tool writes is self-describing: a long_name, and units for
every number (CF-1.8: a flag variable, with flag_values, carries no units; nor does a string)."""
import netCDF4
import pytest

from trackbench import cli
from trackbench.compare import gate, stress, sweep
from trackbench.io import write_netcdf


def undescribed(path) -> list:
    """``name: missing attributes`` for each variable of the netCDF file ``path`` that lacks one."""
    out = []
    with netCDF4.Dataset(path) as nc:
        for name, var in nc.variables.items():
            attrs = set(var.ncattrs())
            need = {"long_name"}
            if var.dtype != str and var.dtype.kind in "fiu" and "flag_values" not in attrs:
                need.add("units")
            if need - attrs:
                out.append(f"{name}: no {', '.join(sorted(need - attrs))}")
    return out


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("metadata")


def test_run_file(folder):
    path = folder / "run.nc"
    assert cli.main(["run", "--tracker", "youngs", "--case", "paper-shear", "--n", "16", "--out", str(path)]) == 0
    assert undescribed(path) == []


def test_sweep_summary_and_baseline(folder):
    res = sweep.run_sweep(sweep.expand("youngs", "paper-shear", "16", cfls="0.25,0.5"),
                          str(folder / "sweep"), workers=1, progress=False, log=lambda m: None)
    assert undescribed(res["summary"]) == []
    assert undescribed(folder / "sweep" / sweep.Config("youngs", "paper-shear", 16, 0.25).filename()) == []
    with netCDF4.Dataset(res["summary"]) as nc:
        status = nc.variables["status"]
        # Every status a summary can hold is declared, each with its word (3, refused, included).
        assert list(status.flag_values) == list(sweep.STATUS_WORDS) == [0, 1, 2, 3]
        assert status.flag_meanings.split() == ["ok", "failed", "not_run", "refused"]
    base = folder / "baseline.nc"
    gate.save_baseline(gate.load_summary(res["summary"]), str(base))
    assert undescribed(base) == []


def test_stress_file(folder):
    ds = stress.stress_tracker("particles", "zalesak", 16, cfls=(0.5, 1.0), cycles=1)
    path = write_netcdf(ds, folder / "stress.nc")
    assert undescribed(path) == []


def test_droplet_file(folder):
    path = folder / "droplet.nc"
    assert cli.main(["droplet", "--scene", "droplet-paper", "--t-end", "0.0005", "--out", str(path)]) == 0
    assert undescribed(path) == []
