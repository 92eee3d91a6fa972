"""Metric sensitivities: AD through the equilibrium and IDAS against central differences."""
import numpy as np
import pytest

from ridsim_sym import pipeline
from ridsim_sym.cli import main
from ridsim_sym.sensitivities import gradient_check, metric_sensitivities
from test_vehicle_files import SMALL

PARAMETERS = ["susp1_k", "susp2_c", "m_w1"]


@pytest.fixture(scope="module")
def released(tmp_path_factory):
    """The small vehicle on flat ground, released from static with the hull moving up and
    pitching: smooth motion (wheels in contact, no terrain vertex), where AD is exact."""
    path = tmp_path_factory.mktemp("sens") / "small.toml"
    path.write_text(SMALL)
    case = pipeline.prepare(str(path), "flat")
    qd0 = np.zeros(case.model.n)
    qd0[case.model.coordinate_names.index("y_h")] = 0.1
    qd0[case.model.coordinate_names.index("theta_h")] = 0.1
    return case, qd0, path


def test_ad_sensitivities_agree_with_central_differences(released):
    case, qd0, _ = released
    ad, metrics = metric_sensitivities(case, PARAMETERS, 3.0, "ad", qd0=qd0, rtol=1e-10)
    fd, metrics_fd = metric_sensitivities(case, PARAMETERS, 3.0, "fd", qd0=qd0, rtol=1e-10)
    assert set(ad) == {"seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2", "hull_peak_g",
                       "absorbed_power_w", "seat_wk_rms_m_s2"}
    for name, value in metrics.items():          # one run integrated two ways
        assert value == pytest.approx(metrics_fd[name], rel=1e-6)
    assert gradient_check(ad, fd) < 1e-3
    # and they are not vanishing: a stiffer front suspension raises the pitch rms
    assert abs(ad["pitch_rms_rad_s2"]["susp1_k"]) * 4e4 > 1e-3 * metrics["pitch_rms_rad_s2"]


def test_sensitivities_cli_prints_the_gradient_table(released, capsys):
    import json
    _, _, path = released
    assert main(["sensitivities", str(path), "--course", "triangle-bump", "--speed", "15",
                 "--t-end", "1.0", "--param", "susp1_k", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["gradients"]["seat_rms_g"]) == {"susp1_k"}
    assert main(["sensitivities", str(path), "--param", "susp_k"]) == 2
    assert "unknown parameter 'susp_k'" in capsys.readouterr().err


def test_ad_sensitivities_run_through_a_ray_contact_compiled_to_c(released):
    """With a C compiler the ray contacts run a C kernel CasADi cannot differentiate; AD uses
    their differentiable twins (CasADi's rays) and agrees with central differences."""
    _, qd0, path = released
    case = pipeline.prepare(str(path), "flat", wheel="adaptive-spring")
    names = ["susp1_k", "K_wheel1"]
    ad, _ = metric_sensitivities(case, names, 0.3, "ad", qd0=qd0, rtol=1e-10)
    fd, _ = metric_sensitivities(case, names, 0.3, "fd", qd0=qd0, rtol=1e-10)
    assert gradient_check(ad, fd) < 1e-3
