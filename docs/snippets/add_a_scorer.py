"""A new scorer: the entropy of the predicted answer (uncertainty sampling).

``H(P(c))`` with ``P(c) = sum_r b(r) p(c | r)``: how unsure the robot is of the human's answer.
Information gain subtracts from it the noise the robot expects anyway, ``E_r H(p(c | r))``, so
the new score is never below the gain: the check below is the property test to write.
docs/howto/add-a-scorer.md explains each step.
"""

import numpy as np

import rrc
from rrc.choice import log_choice_probabilities
from rrc.selection import QueryBatch, ScorerBase


# --8<-- [start:scorer]
class AnswerEntropy(ScorerBase):
    """Entropy of the answer under the belief, in nats (higher is better)."""

    name = "answer_entropy"
    non_negative = True  # allows cost_mode="per_cost"

    def __call__(self, batch: QueryBatch, values: np.ndarray, weights: np.ndarray) -> np.ndarray:
        # values[kept reward, grounding] -> Eq. 1 for every query: [reward, query, choice]
        probabilities = np.exp(log_choice_probabilities(values[:, batch.choices], batch.beta))
        marginal = np.tensordot(weights, probabilities, axes=1)          # [query, choice]
        logs = np.log(np.where(marginal > 0, marginal, 1.0))             # 0 log 0 = 0
        return -(marginal * logs).sum(axis=-1)                           # scores[query]
# --8<-- [end:scorer]


# --8<-- [start:use]
rng = np.random.default_rng(0)
rewards = rrc.fibonacci_sphere(500)
trajectories = rng.uniform(size=(12, 3))
belief = rrc.GridBelief.uniform(rewards).update(
    rrc.Feedback("comparison", trajectories[[0, 1]], answer=0, beta=5.0))
candidates = [QueryBatch.comparisons(trajectories, beta=5.0),
              QueryBatch.demonstration(trajectories, beta=5.0)]

scorer = AnswerEntropy()
assert isinstance(scorer, rrc.Scorer)                     # the protocol best_query needs
query, score = rrc.best_query(candidates, belief, scorer)
cheaper = rrc.best_query(candidates, belief, scorer, costs={"demonstration": 4.0,
                                                            "comparison": 1.0},
                         cost_mode="per_cost").query
print(f"{query.kind} (entropy {score:.3f} nats); per unit of cost: {cheaper.kind}")
# --8<-- [end:use]

# --8<-- [start:property]
kept, weights = scorer.support(belief)
for batch in candidates:
    values = batch.values(belief.rewards[kept])           # what best_query hands a scorer
    entropy = AnswerEntropy()(batch, values, weights)
    gain = rrc.InformationGain()(batch, values, weights)
    assert np.all(gain <= entropy + 1e-12) and np.all(entropy <= np.log(batch.choices.shape[1]))
# --8<-- [end:property]
