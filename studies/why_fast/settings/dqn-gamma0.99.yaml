dqn:
  gamma: 0.99
