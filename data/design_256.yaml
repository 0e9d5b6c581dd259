# Chapter 09, the design chart past N = 128: Eq. 2 and Eq. 5, tolerance in both terms, N = 256.
grid:
  n: 256
  percent: [0.025, 0.05, 0.1, 0.25]
  terms: both
  coupling: [symmetric, asymmetric]
draws: 32
seed: 0
span: 1.3
method: bm6
