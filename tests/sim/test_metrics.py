import math

import numpy as np
import pytest

from afvsc_cli.sim.metrics import (
    high_frequency_share,
    periodogram,
    reversals_per_second,
    rms,
    sign_changes_per_second,
    total_variation_rate,
)
from afvsc_cli.sim.simulator import simulate


def test_high_frequency_share_of_two_sines():
    t = np.arange(0, 50, 0.005)
    slow, fast = 0.4 * np.sin(2 * math.pi * 0.1 * t), 0.05 * np.sin(2 * math.pi * 5.0 * t)
    expected = 0.05**2 / (0.4**2 + 0.05**2)
    assert high_frequency_share(slow + fast, 0.005) == pytest.approx(expected, rel=0.05)
    assert high_frequency_share(slow, 0.005) < 1e-3
    assert high_frequency_share(np.full(100, 2.0), 0.1) == 0.0
    ramp = np.linspace(0.0, 1.0, 500)  # a trend carries no high-frequency power
    assert high_frequency_share(ramp, 0.1) < 1e-6


def test_high_frequency_share_of_switching_at_the_packet_cycle():
    u = 0.3 * (-1.0) ** np.arange(500)  # switching every 100 ms: all power at 5 Hz
    assert high_frequency_share(u, 0.1) > 0.99


def test_sign_changes_and_reversals():
    u = np.array([1.0, 2.0, -1.0, 0.0, -2.0, 3.0, 4.0, 5.0])
    assert sign_changes_per_second(u, 2.0) == pytest.approx(2 / 2.0)  # the zero is skipped
    assert reversals_per_second(u, 2.0) == pytest.approx(4 / 2.0)  # up, down, up, down, up
    assert sign_changes_per_second(np.zeros(5), 1.0) == 0.0


def test_effort_and_total_variation():
    assert rms(np.array([3.0, -4.0])) == pytest.approx(math.sqrt(12.5))
    assert total_variation_rate(np.array([0.0, 1.0, 0.0]), 2.0) == pytest.approx(1.0)


def test_every_summary_has_the_chattering_and_effort_measures(eight):
    for name in ("vsc", "afvsc"):
        r = simulate(eight.for_controller(name, 5.0))
        s = r.summary()
        for key in ("hf_power_share_v_c", "hf_power_share_omega_c", "sign_changes_omega_c_per_s",
                    "reversals_omega_c_per_s", "rms_v_c", "rms_omega_c", "rms_tau_r", "rms_tau_l",
                    "chattering_v", "chattering_omega", "rms_xy_e_odometric", "hf_cutoff_hz"):  # fmt: skip
            assert s[key] is not None and np.isfinite(s[key]), key
        assert s["rms_tau_r"] == pytest.approx(rms(r.column("tau_r")))
        assert s["rms_xy_e_odometric"] == s["rms_xy_e"]  # the ideal controller sees the truth
    vsc = simulate(eight.for_controller("vsc")).summary()
    afvsc = simulate(eight.for_controller("afvsc")).summary()
    assert vsc["hf_power_share_omega_c"] > 0.5 > 0.01 > afvsc["hf_power_share_omega_c"]
    assert vsc["reversals_omega_c_per_s"] > 10 * afvsc["reversals_omega_c_per_s"]
    assert vsc["rms_tau_r"] > 3 * afvsc["rms_tau_r"]  # the chattering costs torque


def test_kinematic_plant_has_no_torque_effort(eight):
    from afvsc_cli.config import KinematicPlant

    exp = eight.for_controller("vsc", 2.0).model_copy(update={"plant": KinematicPlant()})
    s = simulate(exp).summary()
    assert s["rms_tau_r"] is None and s["rms_tau_l"] is None


@pytest.mark.parametrize("n", [4, 5, 64, 501, 10000])
def test_periodogram_by_numpy_fft_equals_scipy_signal(n):
    from scipy.signal import periodogram as scipy_periodogram

    rng = np.random.default_rng(n)
    for u in (rng.standard_normal(n), np.sign(rng.standard_normal(n)) + 3.0,
              np.cumsum(rng.standard_normal(n))):  # fmt: skip
        f, p = periodogram(u, 10.0)
        f_ref, p_ref = scipy_periodogram(u, fs=10.0, window="hann", detrend="constant")
        np.testing.assert_array_equal(f, f_ref)
        np.testing.assert_allclose(p, p_ref, rtol=1e-12, atol=1e-12 * float(np.max(p_ref)))
        share = float(np.sum(p_ref[f_ref > 1.0]) / np.sum(p_ref))
        assert high_frequency_share(u, 0.1) == pytest.approx(share, abs=1e-12, rel=0)


def test_csv_text_is_what_numpy_savetxt_writes(eight, tmp_path):
    import io

    from afvsc_cli.sim.run_folders import CSV_FORMAT, csv_text, write_csv

    r = simulate(eight.for_controller("afvsc", 5.0))
    buf = io.StringIO()
    np.savetxt(buf, r.data, fmt=CSV_FORMAT, delimiter=",", header=",".join(r.columns), comments="")
    assert csv_text(r.columns, r.data) == buf.getvalue()
    write_csv(tmp_path / "t.csv", r.columns, r.data)
    assert (tmp_path / "t.csv").read_bytes() == buf.getvalue().encode()
