"""scripts/curve_average.py against a hand-computed case."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "curve_average.py"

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


def test_curve_average_of_a_hand_computed_case(tmp_path: Path) -> None:
    (tmp_path / "curves.csv").write_text(CURVES)
    args = [sys.executable, str(SCRIPT), str(tmp_path), "--from-step", "10", "--above", "25"]
    done = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    rows = {line.split("|")[1].strip(): line.split("|")[2:-1] for line in done.stdout.splitlines()[2:]}
    mqlc, qcombo = rows["MQLC"], rows["QCOMBO"]
    # MQLC: (10 + 30) / 2 = 20 and (40 + 60) / 2 = 50 (the points at step 0 are left out)
    assert mqlc[0].strip() == "20.0, 50.0" and mqlc[1].strip().startswith("35.00 ±")
    assert qcombo[0].strip() == "10.0, 30.0" and qcombo[1].strip().startswith("20.00 ±")
    # P(MQLC > QCOMBO) over the 4 seed pairs: 20 > 10, 20 < 30, 50 > 10, 50 > 30
    assert qcombo[3].strip().startswith("0.75")
    assert mqlc[4].strip() == "3 / 4" and qcombo[4].strip() == "1 / 4"
    late = subprocess.run(
        [sys.executable, str(SCRIPT), str(tmp_path), "--from-step", "30"], capture_output=True, text=True
    )
    assert late.returncode != 0 and "no curve point at joint step 30" in late.stderr
