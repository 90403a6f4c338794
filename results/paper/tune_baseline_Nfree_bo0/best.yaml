# baseline parameters tuned by igtbench tune (call 19, cost 0.327755)
N: 30
S: 100.0
eps_ub: 0.03293682248015598
