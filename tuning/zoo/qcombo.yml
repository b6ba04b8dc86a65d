# rl-zoo3 hyperparameters of QCOMBO (MQLC with arbitration="individual", MLP networks, no intention).
MultiAgentHighway-v0:
  policy: MlpPolicy
  n_timesteps: 20000
  learning_starts: 100
  env_kwargs:
    scenario: normal
