# Issue 30's comparison (D-37): rrc's learner beside INQUIRE's, its own results and figure.
#   python -m pipelines.linear_domain_inquire [key=value ...]    (make linear_domain_inquire)
# linear_domain's protocol and sizes, then the comparison's settings in the experiment slot:
# experiment=linear_domain_inquire_smoke shrinks it for CI.
# experiment=linear_domain_inquire_full runs it at the README's size, 10 rewards x 10 runs.
defaults:
  - linear_domain
  - override experiment: linear_domain_inquire
  - _self_
