vdn:
  gamma: 0.95
