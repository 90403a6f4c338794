# baseline parameters tuned by igtbench tune (call 19, cost 0.225426)
N: 16
S: 100.0
eps_ub: 0.016319284037025754
