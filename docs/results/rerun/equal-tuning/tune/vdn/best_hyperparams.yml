# best of Optuna study 'vdn-normal-paper': trial 10, mean Reward 74.281
# sb3-mqlc train --algo vdn --hyperparams best_hyperparams.yml ...; compare --algos vdn ... --hyperparams ...
vdn:
  batch_size: 128
  buffer_size: 50000
  exploration_final_eps: 0.08535453890719731
  exploration_fraction: 0.11413302727437047
  gamma: 0.9668322141739456
  learning_rate: 0.0015194897063820019
  target_update_interval: 87
