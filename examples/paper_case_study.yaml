# The paper's case study (Cristoiu et al. 2025): simulated annealing on the nodes of the set-1
# path of the IRB140, with the settings of its Table 5, on the kinematics its figures use
# (Table 2 read as standard DH: the irb140-paper preset). Run it with
#   pathopt run examples/paper_case_study.yaml
# Results: results/paper_case_study/ at the top of the repository (relative to this file).
robot: irb140-paper
targets: irb140_set1_targets.csv      # Table 3, degrees: one set, its id is "irb140_set1_targets"
baselines: [linear, cubic, quintic]
methods:
  - name: anneal
    method: anneal
    shape: per_segment
    nodes: 20              # z, internal nodes per segment
    density: 320           # samples per station interval
    creg: 1e-6             # weight of R [m/rad^2]
    iterations: 100
    delta0_deg: 5          # initial perturbation sigma [deg]
    delta_min_deg: 0.1     # final perturbation sigma [deg]
    time_budget: none      # the paper's objective: length alone (pathopt's default keeps MoveJ's cycle time)
seeds: [1]
output: ../results/paper_case_study
