# Chapter 09 at N = 512: the ideal chain's own return f(T_R) is 0.70 here, below the class threshold 0.8,
# so no tolerance keeps "recurrence" in the book's sense; a few draws show where R sits against the ideal.
grid:
  n: 512
  percent: [0.01, 0.05]
  terms: both
  coupling: symmetric
draws: 6
seed: 0
span: 1.3
method: bm6
