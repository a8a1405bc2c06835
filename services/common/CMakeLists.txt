# mesh library (below)
