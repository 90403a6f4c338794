# predictive parameters tuned by igtbench tune (call 10, cost 0.180442)
N: 16
S: 10000000.0
eps_ub: 0.0022938540027921755
