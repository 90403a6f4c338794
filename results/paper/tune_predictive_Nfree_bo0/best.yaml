# predictive parameters tuned by igtbench tune (call 18, cost 0.157775)
N: 8
S: 4399644.322467424
eps_ub: 0.0045375064511587165
