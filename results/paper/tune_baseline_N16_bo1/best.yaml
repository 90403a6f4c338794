# baseline parameters tuned by igtbench tune (call 18, cost 0.262636)
N: 16
S: 100.0
eps_ub: 0.022795075512600516
