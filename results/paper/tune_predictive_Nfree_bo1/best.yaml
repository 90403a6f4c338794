# predictive parameters tuned by igtbench tune (call 19, cost 0.165948)
N: 14
S: 100.0
eps_ub: 0.001
