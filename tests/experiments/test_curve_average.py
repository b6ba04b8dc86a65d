"""sb3-mqlc curve-average against a hand-computed case."""

from __future__ import annotations

from pathlib import Path

import pytest

from sb3_mqlc.cli import main
from sb3_mqlc.experiments.curve_average import curve_means

CURVES = """row,train_seed,joint_steps,length,speed,reward
MQLC,0,0,1,1,5
MQLC,0,10,1,1,10
MQLC,0,20,1,1,30
MQLC,1,0,1,1,99
MQLC,1,10,1,1,40
MQLC,1,20,1,1,60
QCOMBO,0,10,1,1,10
QCOMBO,0,20,1,1,10
QCOMBO,1,10,1,1,20
QCOMBO,1,20,1,1,40
"""


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = 0
    try:
        main(argv)
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_curve_average_of_a_hand_computed_case(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "curves.csv").write_text(CURVES)
    code, stdout, stderr = _run(["curve-average", str(tmp_path), "--from-step", "10", "--above", "25"], capsys)
    assert code == 0, stderr
    rows = {line.split("|")[1].strip(): line.split("|")[2:-1] for line in stdout.splitlines()[2:]}
    mqlc, qcombo = rows["MQLC"], rows["QCOMBO"]
    # MQLC: (10 + 30) / 2 = 20 and (40 + 60) / 2 = 50 (the points at step 0 are left out)
    assert mqlc[0].strip() == "20.0, 50.0" and mqlc[1].strip().startswith("35.00 ±")
    assert qcombo[0].strip() == "10.0, 30.0" and qcombo[1].strip().startswith("20.00 ±")
    # P(MQLC > QCOMBO) over the 4 seed pairs: 20 > 10, 20 < 30, 50 > 10, 50 > 30
    assert qcombo[3].strip().startswith("0.75")
    assert mqlc[4].strip() == "3 / 4" and qcombo[4].strip() == "1 / 4"
    late, _, stderr = _run(["curve-average", str(tmp_path), "--from-step", "30"], capsys)
    assert late != 0 and "no curve point at joint step 30" in stderr
    assert late == 2 and "sb3-mqlc: error: " in stderr and "Traceback" not in stderr


def test_curve_means_per_seed_by_hand(tmp_path: Path) -> None:
    (tmp_path / "curves.csv").write_text(CURVES)
    rows = curve_means(tmp_path / "curves.csv", 10, 25)
    assert rows["MQLC"] == [(0, 20.0, 1, 2), (1, 50.0, 2, 2)]
    assert rows["QCOMBO"] == [(0, 10.0, 0, 2), (1, 30.0, 1, 2)]


def test_curve_average_of_a_missing_folder_or_file_is_a_clean_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("SB3_MQLC_TRACEBACK", raising=False)
    code, _, stderr = _run(["curve-average", str(tmp_path / "missing")], capsys)
    assert code == 2 and "sb3-mqlc: error: no such folder:" in stderr and "missing'" in stderr, stderr
    assert "Traceback" not in stderr
    code, _, stderr = _run(["curve-average", str(tmp_path)], capsys)  # a folder without curves.csv
    assert code == 2 and "sb3-mqlc: error: no curves.csv in:" in stderr and "Traceback" not in stderr, stderr
    code, _, stderr = _run(["curve-average", str(tmp_path), "--above", "nan"], capsys)
    assert code == 2 and "argument --above: must be a finite number, got nan" in stderr
