# The paper's annealing against three NLopt algorithms on set 1 of the real IRB140 (modified DH),
# 3 s each for the NLopt ones, each within MoveJ's cycle time (the default time budget), and L-BFGS
# on the pure length (time_budget: none) for comparison: about 15 s on 2 workers. Run it with
#   pathopt run examples/compare_optimisers.yaml --workers 2
# NLopt methods stop on their time budget, so their figures move a little from run to run.
robot: irb140
targets: irb140_set1_targets.csv
methods:
  - {name: anneal, method: anneal, iterations: 100}
  - {name: lbfgs, method: "nlopt:LD_LBFGS", maxtime: 3}
  - {name: slsqp, method: "nlopt:LD_SLSQP", maxtime: 3}
  - {name: bobyqa, method: "nlopt:LN_BOBYQA", maxtime: 3}
  - {name: lbfgs-length, method: "nlopt:LD_LBFGS", maxtime: 3, time_budget: none}
seeds: [1]
output: ../results/compare_optimisers
