# @package _global_
# The comparison in linear_dynamical_system at smoke size: the comparison's smoke preset.
defaults:
  - linear_domain_inquire_smoke
  - _self_
