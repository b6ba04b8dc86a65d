# rl-zoo3 hyperparameters of MQLC (--conf-file); the paper's Table 3 defaults are MQLC's own.
# The env kwargs must also be given with --env-kwargs on the command line: rl-zoo3 applies the
# ones below to the training env only, and builds its evaluation env from the command line's.
MultiAgentHighway-v0:
  policy: MultiAgentHighway
  n_timesteps: 20000
  learning_starts: 100
  env_kwargs:
    scenario: normal
    config: {intention: gcn_gru}
