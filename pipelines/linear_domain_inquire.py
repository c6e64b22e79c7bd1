"""Issue 30's comparison (D-37) as its own figure: rrc's learner beside INQUIRE's.

``python -m pipelines.linear_domain_inquire`` (``make linear_domain_inquire``) runs linear_domain's
protocol and tasks (:mod:`pipelines.linear_domain`: the config, the runs, the table ``results``
with the columns ``teacher``, ``reading`` and ``candidates``) with the comparison's settings
(conf/linear_domain_inquire.yaml: conf/linear_domain.yaml, then
conf/experiment/linear_domain_inquire.yaml: rrc all kinds and INQUIRE's no-demos, every teacher,
both readings of a correction). Its outputs are its own: ``results/linear_domain_inquire/``, the
figure ``linear_domain_inquire`` (a panel per teacher) and D-37's claims
(:mod:`pipelines.linear_domain.comparison`); the default linear_domain run's results, figure and
claims are left as they are. Its tasks are linear_domain's, cached with them. Its domain is
``linear_combo``: ``domain=linear_dynamical_system`` is refused in one line, that domain's
comparison being :mod:`pipelines.linear_domain_inquire_lds` (D-42).
"""

from pipelines.framework import hydra_entry
from pipelines.linear_domain import Config, estimate, run
from pipelines.linear_domain.comparison import FIGURE, claims, plot, validator

validate = validator("linear_combo")

# D-37 (c): rrc's library scores a correction of every shown trajectory as separate choice sets
KNOWN_FAILURES = ("issue 30: rrc all kinds on INQUIRE's full candidate set takes at most 1/10",)

__all__ = ["FIGURE", "KNOWN_FAILURES", "Config", "claims", "estimate", "main", "plot", "run",
           "validate"]

main = hydra_entry(__name__, config_name="linear_domain_inquire")

if __name__ == "__main__":
    main()
