# The current loss in the plane (Figure 1): α is the point-pair form of the data's start and end.
_target_: deepcurrents.objectives.PlanarCurrentObjective
metric: null                # Euclidean; conf/exp/planar_semicircle.yaml sets the semicircle's metric
