"""The standard case from Python equals the CLI's: the summary (every number but the wall time) and the waveforms."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import sphygmo

from conftest import read_json


def test_summary_equals_the_clis_summary_json(standard_py, standard_cli):
    cli = read_json(standard_cli / "summary.json")
    py = dict(standard_py.summary)
    # The CLI adds the waveform markers it prints (issue #14) to its summary.json; the library's summary has none.
    markers = cli.pop("waveform_markers")
    assert 5.0 < markers["carotid_femoral_pwv_m_s"] < 9.0, markers
    assert set(py) == set(cli), set(py) ^ set(cli)
    cli.pop("wall_seconds")
    assert py.pop("wall_seconds") > 0
    # The same library code on the same inputs: equal to the last bit, not to a tolerance.
    assert py == cli
    assert py["converged"] is True and py["heart_rate_bpm"] == pytest.approx(72.0, abs=0.05)
    assert sorted(py["sites"]) == sorted(["aortic root", "carotid", "brachial", "radial", "femoral", "tibial"])


def test_waveforms_equal_the_clis_csv_to_its_printed_digits(standard_py, standard_cli):
    csv = pd.read_csv(standard_cli / "waveforms.csv", comment="#")
    df = standard_py.to_pandas()
    assert list(df.columns) == list(csv.columns)
    assert len(df) == len(csv) == len(standard_py.time_s)
    # waveforms.csv prints time with 5 decimals, pressure and velocity with 4, flow with 5: half a unit of the last.
    for col in csv.columns:
        decimals = 5 if col == "time_s" or col.endswith("_flow_ml_s") else 4
        err = np.max(np.abs(df[col].to_numpy() - csv[col].to_numpy()))
        assert err <= 0.5 * 10.0**-decimals + 1e-12, (col, err)


def test_result_accessors_are_numpy_in_clinical_units(standard_py):
    r = standard_py
    p = r.pressure("radial")
    assert isinstance(p, np.ndarray) and p.dtype == np.float64 and p.shape == r.time_s.shape
    assert r.sample_interval_s == pytest.approx(1e-3)
    assert r.period_s == pytest.approx(60.0 / 72.0)
    site = r.summary["sites"]["radial"]
    assert p.max() == pytest.approx(site["systolic_mmhg"]) and p.min() == pytest.approx(site["diastolic_mmhg"])
    assert r.lv_volume_ml.max() == pytest.approx(r.summary["lv_edv_ml"])
    with pytest.raises(KeyError, match="no site or probe 'wrist'"):
        r.pressure("wrist")


def test_parameters_and_options_change_the_run_as_asked():
    net = sphygmo.Network.standard()
    r = net.simulate(hr=90, svr=1.2, friction="poiseuille", wall="elastic", tolerance=0.02, probes=[(11, 0.25)])
    s = r.summary
    assert s["heart_rate_bpm"] == pytest.approx(90.0, abs=0.1)
    assert s["parameters"]["hr"] == 90.0
    assert s["parameters"]["svr_scale"] == pytest.approx(1.2 / net.peripheral_resistance_pru)
    assert "segment11_at0.25" in r.sites
    assert "segment11_at0.25_pressure_mmhg" in r.to_pandas().columns


def test_all_27_parameters_of_table_4_1_are_settable():
    table = sphygmo.parameters()
    assert [p["number"] for p in table] == list(range(1, 28))
    by = {p["name"]: p for p in table}
    assert by["omega"]["unit"] == "%" and by["viscosity"]["unit"] == "cP" and by["kc"]["unit"] == ""
    net = sphygmo.Network.standard()
    base = net.simulate(tolerance=0.02).summary
    s = net.simulate(tolerance=0.02, r_pa=0.2, c_v=60.0, viscosity=6.0, kc=1.0, tau_wk=0.5).summary
    assert len(s["parameters"]) == 27
    assert s["parameters"]["r_pa"] == 0.2 and s["parameters"]["kc"] == 1.0 and s["parameters"]["viscosity"] == 6.0
    # Closing part of the splanchnic beds raises the peripheral resistance, so the mean pressure.
    s = net.simulate(tolerance=0.02, splanchnic_scale=0.5).summary
    assert s["sites"]["aortic root"]["mean_mmhg"] > base["sites"]["aortic root"]["mean_mmhg"]
    with pytest.raises(sphygmo.ParameterError, match="kc = 2 is outside its allowed range"):
        net.simulate(kc=2.0)


def test_networks_from_toml_and_openbf_are_the_clis(sphygmo_bin, tmp_path):
    from conftest import REPO, run_cli

    exported = run_cli(sphygmo_bin, "network", "export").stdout
    assert sphygmo.Network.from_toml(exported).content_hash == sphygmo.Network.standard().content_hash
    yaml = REPO / "tests" / "openbf" / "bifurcation.yaml"
    converted = run_cli(sphygmo_bin, "import", "openbf", str(yaml)).stdout
    net = sphygmo.Network.from_openbf(yaml)
    assert net.content_hash == sphygmo.Network.from_toml(converted).content_hash
    assert sphygmo.Network.from_toml(net.to_toml()).content_hash == net.content_hash


def test_the_gil_is_released_while_the_model_runs():
    import threading
    import time

    net = sphygmo.Network.standard()
    done = threading.Event()
    out = {}

    def work():
        # The default physics (Zielke friction, viscoelastic wall): two beats take about 0.3 s since the solver's
        # speed-up (issue #13), long enough for Python to tick alongside; the elastic Poiseuille run now takes 0.1 s.
        out["result"] = net.simulate(beats=2, allow_unconverged=True)
        done.set()

    ticks = 0
    worker = threading.Thread(target=work)
    worker.start()
    while not done.is_set():
        time.sleep(0.005)
        ticks += 1
    worker.join()
    assert out["result"].summary["beats"] == 2
    # Python ran alongside the run all the while.
    assert ticks > 20, ticks
