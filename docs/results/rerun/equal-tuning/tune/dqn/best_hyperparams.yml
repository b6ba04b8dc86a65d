# best of Optuna study 'dqn-normal-paper': trial 15, mean Reward 49.926
# sb3-mqlc train --algo dqn --hyperparams best_hyperparams.yml ...; compare --algos dqn ... --hyperparams ...
dqn:
  batch_size: 128
  buffer_size: 50000
  exploration_final_eps: 0.06713440637291554
  exploration_fraction: 0.26018151675543233
  gamma: 0.9892630558413297
  gradient_steps: 1
  learning_rate: 0.00023918421910027306
  policy_kwargs:
    net_arch:
    - 400
    - 300
  target_update_interval: 948
  train_freq: 3
