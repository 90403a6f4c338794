# predictive parameters tuned by igtbench tune (call 25, cost 0.171485)
N: 4
S: 10000000.0
eps_ub: 0.001
