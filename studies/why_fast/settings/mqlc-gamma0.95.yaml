mqlc:
  gamma: 0.95
