mqlc:
  gamma: 0.99
