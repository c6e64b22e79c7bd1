"""rrc: reward-rational (implicit) choice (Jeon, Milli & Dragan, NeurIPS 2020).

Every kind of human feedback is a choice ``c*`` from a choice set ``C`` whose choices are grounded
in trajectories; with linear rewards ``r(xi) = w . phi(xi)`` a choice set is the matrix of its
choices' features, and the human's choice is Boltzmann-rational in the reward (Eq. 1). The core
names are importable from ``rrc`` directly:

- feedback: :class:`Feedback` (one record for every kind of the paper's Table 1; unanswered, it
  is a query), :class:`FeedbackEnvironment` (what an environment provides to ground it),
  :data:`KINDS`; :func:`register_kind` and :func:`register_model` add a kind and an answer
  model of one's own (:mod:`rrc.kinds` holds which model each kind answers with);
- Eq. 1: :func:`log_choice_probabilities`, :func:`choice_probabilities`, :func:`expected_value`,
  :func:`boltzmann_entropy`; Appendix A: :func:`beta_from_epsilon`, :func:`epsilon_from_beta`;
- beliefs, one protocol (:class:`BeliefProtocol`: ``update(feedback)``, ``probabilities``,
  ``support()``, ``mean()``, ``map()``, ``entropy()``): :class:`GridBelief` (soft, Eq. 6;
  ``Belief``, its former name, stays an alias for a release), :class:`FeasibleSet` (hard
  constraints), :class:`ParticleBelief` (particles that move as the belief concentrates),
  :class:`RationalityBelief` (a beta per kind inferred with the reward);
  :func:`kl_divergence`;
- reward spaces: :func:`fibonacci_sphere`, :func:`octant`, :func:`circle`,
  :func:`sphere_samples` (any number of features);
- meta-choice (Eq. 9-12): :func:`type_values`, :func:`type_log_probabilities`,
  :func:`joint_log_probabilities`, :func:`metareasoning_log_likelihood`,
  :func:`naive_log_likelihood`, :func:`answer_probabilities`;
- query selection (Appendix C) over candidates of any kind: :func:`best_query` with a
  :class:`Scorer` (:class:`HardVolumeRemoval`, :class:`InformationGain`,
  :class:`SoftVolumeRemoval`, :class:`RandomScorer`; decision-aware:
  :class:`ExpectedRegretReduction`, :class:`OptimalPlanInformation`), :class:`QueryBatch`,
  :func:`candidate_queries`, :func:`information_gain`; candidate generators
  (:class:`CandidateGenerator`: :class:`FixedCandidates`, :class:`SampledCandidates`,
  :class:`OptimizedCandidates`) and k queries at once, :func:`best_queries`;
- the active learning loop: :func:`active_learning`, :class:`RationalHuman`,
  :class:`BoltzmannHuman`, :class:`LearningRun`;
- metrics and statistics: :func:`regret`, :func:`volume`, :func:`diameter`, :mod:`rrc.stats`.

Examples
--------
>>> import numpy as np
>>> import rrc
>>> rewards = rrc.fibonacci_sphere(500)                     # rewards[reward, feature]
>>> shown = np.array([[0.2, 0.9, 0.1], [0.7, 0.1, 0.3]])    # two trajectories' features
>>> answer = rrc.Feedback("comparison", shown, answer=0, beta=5.0)
>>> belief = rrc.GridBelief.uniform(rewards).update(answer)
>>> bool(belief.entropy() < np.log(len(rewards)))           # the answer was informative
True
"""

from rrc import selection, stats
from rrc.answers import register_model
from rrc.belief import (
    Belief,
    BeliefProtocol,
    FeasibleSet,
    GridBelief,
    RationalityBelief,
    kl_divergence,
)
from rrc.choice import (
    beta_from_epsilon,
    boltzmann_entropy,
    choice_probabilities,
    epsilon_from_beta,
    expected_value,
    log_choice_probabilities,
)
from rrc.feedback import KINDS, Feedback, FeedbackEnvironment
from rrc.kinds import register_kind
from rrc.learning import BoltzmannHuman, LearningRun, RationalHuman, active_learning
from rrc.meta import (
    answer_probabilities,
    joint_log_probabilities,
    metareasoning_log_likelihood,
    naive_log_likelihood,
    type_log_probabilities,
    type_values,
)
from rrc.metrics import diameter, regret, volume
from rrc.particles import ParticleBelief
from rrc.reward_space import circle, fibonacci_sphere, octant, sphere_samples
from rrc.selection import (
    CandidateGenerator,
    ExpectedRegretReduction,
    FixedCandidates,
    HardVolumeRemoval,
    InformationGain,
    OptimalPlanInformation,
    OptimizedCandidates,
    QueryBatch,
    RandomScorer,
    SampledCandidates,
    ScoredQuery,
    Scorer,
    SoftVolumeRemoval,
    best_queries,
    best_query,
    candidate_queries,
    information_gain,
)

__version__ = "0.1.0"

__all__ = [
    "KINDS",
    "Belief",
    "BeliefProtocol",
    "BoltzmannHuman",
    "CandidateGenerator",
    "ExpectedRegretReduction",
    "FeasibleSet",
    "Feedback",
    "FeedbackEnvironment",
    "FixedCandidates",
    "GridBelief",
    "HardVolumeRemoval",
    "InformationGain",
    "LearningRun",
    "OptimalPlanInformation",
    "OptimizedCandidates",
    "ParticleBelief",
    "QueryBatch",
    "RandomScorer",
    "RationalHuman",
    "RationalityBelief",
    "SampledCandidates",
    "ScoredQuery",
    "Scorer",
    "SoftVolumeRemoval",
    "active_learning",
    "answer_probabilities",
    "best_queries",
    "best_query",
    "beta_from_epsilon",
    "boltzmann_entropy",
    "candidate_queries",
    "choice_probabilities",
    "circle",
    "diameter",
    "epsilon_from_beta",
    "expected_value",
    "fibonacci_sphere",
    "information_gain",
    "joint_log_probabilities",
    "kl_divergence",
    "log_choice_probabilities",
    "metareasoning_log_likelihood",
    "naive_log_likelihood",
    "octant",
    "register_kind",
    "register_model",
    "regret",
    "selection",
    "sphere_samples",
    "stats",
    "type_log_probabilities",
    "type_values",
    "volume",
]
