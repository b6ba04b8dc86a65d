qcombo:
  gamma: 0.95
