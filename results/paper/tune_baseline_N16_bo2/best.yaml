# baseline parameters tuned by igtbench tune (call 19, cost 0.241239)
N: 16
S: 100.0
eps_ub: 0.01741338159868382
