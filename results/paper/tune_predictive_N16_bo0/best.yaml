# predictive parameters tuned by igtbench tune (call 4, cost 0.180136)
N: 16
S: 3073.781785362612
eps_ub: 0.0013286561870590173
