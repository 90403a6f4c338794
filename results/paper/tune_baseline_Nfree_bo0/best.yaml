# baseline parameters tuned by igtbench tune (call 18, cost 0.327145)
N: 30
S: 100.0
eps_ub: 0.03343359942838606
