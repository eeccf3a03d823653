"""``fid export --matlab``: the script carries the model's dead time (FOMCON fotf's ioDelay,
zpk's InputDelay) and builds one fotf/zpk per input of a several-input model."""

from fid.report._export import matlab_script

RATIONAL = {
    "zeros": [[-1.0, 0.0]], "poles": [[-2.0, 0.0], [-3.0, 0.5]], "gain": 2.5, "order": 6,
    "band": [0.01, 100.0], "max_magnitude_error_db": 0.02, "max_phase_error_deg": 0.3,
}  # fmt: skip


def _doc(**model):
    base = {"alpha": 0.5, "num": [1.0, 2.0], "den": [1.0, 3.0, 2.0], "delay": 0.0}
    return {
        "method": "oe", "source": {"run": "r"}, "fid_version": "0", "rational": RATIONAL,
        "model": {**base, **model},
    }  # fmt: skip


def test_no_delay_no_delay_argument():
    text = matlab_script(_doc())
    assert "G = fotf([1.0 3.0 2.0], [1.0 0.5 0.0], [1.0 2.0], [0.5 0.0]);" in text
    assert "H = zpk(" in text and "InputDelay" not in text


def test_a_dead_time_reaches_both_models():
    text = matlab_script(_doc(delay=0.437))
    assert "G = fotf([1.0 3.0 2.0], [1.0 0.5 0.0], [1.0 2.0], [0.5 0.0], 0.437);" in text
    assert "2.5, 'InputDelay', 0.437);" in text


def test_several_inputs_one_model_each():
    inputs = [
        {"name": "u1", "num": [1.0, 2.0], "delay": 0.2, "rational": RATIONAL},
        {"name": "u2", "num": [0.5], "delay": 0.0, "rational": RATIONAL},
    ]
    text = matlab_script(_doc(inputs=inputs))
    assert "G1 = fotf([1.0 3.0 2.0], [1.0 0.5 0.0], [1.0 2.0], [0.5 0.0], 0.2);" in text
    assert "G2 = fotf([1.0 3.0 2.0], [1.0 0.5 0.0], [0.5], [0.0]);" in text
    assert text.count("zpk(") == 2 and "'InputDelay', 0.2);" in text
    assert "% input 2: u2" in text
