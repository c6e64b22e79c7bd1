"""Issue 30's comparison (D-37) in INQUIRE's second domain, ``linear_dynamical_system`` (D-42).

``python -m pipelines.linear_domain_inquire_lds`` (``make linear_domain_inquire``, its second
step) runs :mod:`pipelines.linear_domain_inquire`'s comparison, the same config
(conf/linear_domain_inquire_lds.yaml: conf/linear_domain_inquire.yaml with ``domain:
linear_dynamical_system``), tasks and table, in INQUIRE's linear dynamical system
(:mod:`pipelines.linear_domain.lds`): rrc all kinds and INQUIRE's no-demos, every teacher, both
readings of a correction. Its outputs are its own: ``results/linear_domain_inquire_lds/`` (the
table with its first column ``domain``), the figure ``linear_domain_inquire_lds`` (a panel per
teacher) and D-37's three claims under that name (:mod:`pipelines.linear_domain.comparison`).
The two learners run here on the same draws, so the claims compare them as in ``linear_combo``;
INQUIRE published no numbers for this domain, and none are drawn. Another domain is refused in
one line. Its tasks are linear_domain's, cached with them (their keys hold the domain).
"""

from pipelines.framework import hydra_entry
from pipelines.linear_domain import Config, comparison, estimate, run
from pipelines.linear_domain_inquire import KNOWN_FAILURES

FIGURE = "linear_domain_inquire_lds"

__all__ = ["FIGURE", "KNOWN_FAILURES", "Config", "claims", "estimate", "main", "plot", "run",
           "validate"]

validate = comparison.validator("linear_dynamical_system")


def claims(tables: dict) -> list:
    """D-37's claims (:func:`pipelines.linear_domain.comparison.claims`) under this figure's
    name."""
    return comparison.claims(tables, figure=FIGURE)


def plot(tables: dict) -> dict:
    """The image ``linear_domain_inquire_lds``: a panel per teacher
    (:func:`pipelines.linear_domain.comparison.plot`)."""
    return comparison.plot(tables, figure=FIGURE)


main = hydra_entry(__name__, config_name="linear_domain_inquire_lds")

if __name__ == "__main__":
    main()
