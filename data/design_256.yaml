# Chapter 09, the design chart past N = 128: Eq. 2 and Eq. 5, tolerance in both terms, N = 256.
# The ideal chain's own return f(T_R) is 0.838 at N = 256 (0.919 at N = 128), so the tolerances
# that matter are small: the grid brackets tau_90 from below (0.01 %).
grid:
  n: 256
  percent: [0.01, 0.025, 0.05, 0.1]
  terms: both
  coupling: [symmetric, asymmetric]
draws: 16
seed: 0
span: 1.3
method: bm6
