# The flight world of FlightPref (docs/flightpref.md) for the study (env=flights, pipelines/study/flight.py):
# a query shows the 3 flights of one FlightPref round; a person picks one or says what they want.
# The grounding of words is conf/flightpref.yaml's, fitted on train.json (cached after a first start).
_target_: pipelines.study.flight.FlightStudyWorld
pool: train               # whose rounds' option sets are asked: train or eval
first_round: 0            # the first round (of those with an utterance) asked
option_sets: 24           # query sets: this many rounds' options
reading: mixed            # how words are read: mixed, reward or action (docs/flightpref.md)
