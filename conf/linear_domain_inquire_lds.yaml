# Issue 30's comparison (D-37) in INQUIRE's second domain (D-42): its own results and figure.
#   python -m pipelines.linear_domain_inquire_lds [key=value ...]    (make linear_domain_inquire)
# The comparison's config (conf/linear_domain_inquire.yaml: linear_domain's protocol and sizes,
# the comparison's settings in the experiment slot) in linear_dynamical_system;
# experiment=linear_domain_inquire_lds_smoke shrinks it for CI.
# experiment=linear_domain_inquire_full runs it at the README's size, 10 rewards x 10 runs.
defaults:
  - linear_domain_inquire
  - _self_

domain: linear_dynamical_system
