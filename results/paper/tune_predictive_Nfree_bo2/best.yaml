# predictive parameters tuned by igtbench tune (call 14, cost 0.148803)
N: 10
S: 10000000.0
eps_ub: 0.001
