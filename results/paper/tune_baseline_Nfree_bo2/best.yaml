# baseline parameters tuned by igtbench tune (call 16, cost 0.231684)
N: 23
S: 100.0
eps_ub: 0.012072507849930712
