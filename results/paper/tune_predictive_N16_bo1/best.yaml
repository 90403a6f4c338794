# predictive parameters tuned by igtbench tune (call 10, cost 0.180436)
N: 16
S: 10000000.0
eps_ub: 0.0022895224163512946
