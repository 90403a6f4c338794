# baseline parameters tuned by igtbench tune (call 10, cost 0.329622)
N: 16
S: 1766.8150454226213
eps_ub: 0.047999999999999994
