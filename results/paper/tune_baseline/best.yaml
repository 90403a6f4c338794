# baseline parameters tuned by igtbench tune (call 16, cost 0.26544)
N: 30
S: 1977857.2373741404
eps_ub: 0.001
