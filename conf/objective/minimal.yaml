# Current loss with the Euclidean metric only (§5.1: no surface loss, no boundary weighting).
_target_: deepcurrents.objectives.CurrentObjective
