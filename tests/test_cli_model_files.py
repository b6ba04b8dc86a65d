"""``evaluate`` / ``record`` read the algorithm from the model file; a contradiction or a bad file is one error."""

from __future__ import annotations

import contextlib
import io

import pytest

from sb3_mqlc import MQLC, QCOMBO, VDN
from sb3_mqlc.baselines.dqn import make_dqn
from sb3_mqlc.cli import main
from sb3_mqlc.envs import make_joint_vec_env
from sb3_mqlc.experiments.algos import algo_of_model
from tests.helpers import SMALL_NETS, TINY, TINY_JSON


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    root = tmp_path_factory.mktemp("models")
    venv = make_joint_vec_env("sparse", config=TINY)
    intention = make_joint_vec_env("sparse", config={**TINY, "intention": "constant_velocity"})
    saved = {
        "qcombo": QCOMBO("MlpPolicy", venv, policy_kwargs=SMALL_NETS["MlpPolicy"]),
        "mqlc": MQLC("MultiAgentHighway", intention, policy_kwargs=SMALL_NETS["MultiAgentHighway"]),
        "vdn": VDN("MlpPolicy", venv),
        "dqn": make_dqn(venv, policy_kwargs={"net_arch": [8]}),
    }
    for name, model in saved.items():
        model.save(root / f"{name}.zip")
    (root / "broken.zip").write_bytes(b"PK\x03\x04 not really a zip")
    return root


@pytest.mark.parametrize("name", ["qcombo", "mqlc", "vdn", "dqn"])
def test_the_model_file_names_its_row(models, name):
    assert algo_of_model(models / f"{name}.zip") == name  # mqlc: F = 7, the intention row


def test_evaluate_without_algo_reads_it_from_the_model(models):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        main(
            [
                "evaluate",
                "--model",
                str(models / "mqlc.zip"),
                "--scenario",
                "sparse",
                "--config",
                TINY_JSON,
                "--eval-episodes",
                "1",
            ]
        )
    assert out.getvalue().startswith("mqlc ")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--algo", "dqn", "--model", "mqlc.zip"], "holds a MQLCPolicy model (qcombo, mqlc"),
        (["--model", "broken.zip"], "not a readable SB3 model file"),
        (["--model", "qcombo.zip", "--scenario", "normal"], "the saved model controls 2 agents but the env has 3"),
    ],
)
def test_evaluate_refuses_what_the_model_file_contradicts(models, capsys, argv, message):
    argv = [a if not a.endswith(".zip") else str(models / a) for a in argv]
    if "--scenario" not in argv:
        argv += ["--scenario", "sparse", "--config", TINY_JSON]
    with pytest.raises(SystemExit) as exit_info:
        main(["evaluate", *argv, "--eval-episodes", "1"])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "sb3-mqlc: error:" in err and message in err and "Traceback" not in err, err


def test_load_refuses_another_algorithms_file_and_corrupt_files(models, tmp_path):
    from sb3_mqlc import QMIX

    with pytest.raises(ValueError, match=r"holds a MlpPolicy policy \(a VDN model\); MQLC.load expects .*use VDN.load"):
        MQLC.load(models / "vdn.zip")
    with pytest.raises(ValueError, match=r"\(a MQLC model\); VDN.load expects"):
        VDN.load(models / "qcombo.zip")
    qmix = tmp_path / "qmix.zip"
    QMIX("MlpPolicy", make_joint_vec_env("sparse", config=TINY)).save(qmix)
    with pytest.raises(ValueError, match=r"\(a QMIX model\); VDN.load expects"):  # QMIX's policy subclasses VDN's
        VDN.load(qmix)
    assert isinstance(MQLC.load(models / "qcombo.zip"), MQLC)  # QCOMBO is a switch of MQLC
    truncated = tmp_path / "truncated.zip"
    truncated.write_bytes((models / "mqlc.zip").read_bytes()[:2000])
    for bad in (truncated, models / "broken.zip"):
        with pytest.raises(ValueError, match="not a readable SB3 model file"):
            MQLC.load(bad)
