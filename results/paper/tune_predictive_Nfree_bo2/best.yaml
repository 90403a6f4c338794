# predictive parameters tuned by igtbench tune (call 14, cost 0.1518)
N: 8
S: 534.6559319471102
eps_ub: 0.004573528771403869
