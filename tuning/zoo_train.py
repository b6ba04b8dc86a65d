"""rl-zoo3's ``train`` with MQLC and QCOMBO registered (as SBX documents for its algorithms).

    python tuning/zoo_train.py --algo mqlc --env MultiAgentHighway-v0 --gym-packages sb3_mqlc \
        --conf-file tuning/zoo/mqlc.yml --env-kwargs "scenario:'normal'"
    python tuning/zoo_train.py --algo mqlc --env MultiAgentHighway-v0 --gym-packages sb3_mqlc \
        --conf-file tuning/zoo/mqlc.yml --env-kwargs "scenario:'normal'" \
        -optimize --n-trials 20 --storage logs/mqlc_zoo.log --study-name mqlc-zoo

Same as ``python -m sb3_mqlc.tuning.zoo``; takes every argument of ``python -m rl_zoo3.train``.
"""

from rl_zoo3.train import train

from sb3_mqlc.tuning.zoo import register_with_rl_zoo3

register_with_rl_zoo3()

if __name__ == "__main__":
    train()
