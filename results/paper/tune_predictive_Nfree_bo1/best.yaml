# predictive parameters tuned by igtbench tune (call 18, cost 0.168236)
N: 14
S: 10000000.0
eps_ub: 0.001
