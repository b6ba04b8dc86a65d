dqn:
  gamma: 0.95
