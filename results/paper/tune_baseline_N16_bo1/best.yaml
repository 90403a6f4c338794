# baseline parameters tuned by igtbench tune (call 14, cost 0.219191)
N: 16
S: 100.0
eps_ub: 0.014986754838605515
