"""Performance evaluation: fly every dilated mission on a physics model of a vehicle.

``evaluate(segments, vehicle) -> EvaluationResult`` (tables ``timeseries``,
``segment_results``, ``mission_results``); one small module per discipline.
"""

from uamsim.performance.solver.evaluate import EvaluationResult, evaluate

__all__ = ["EvaluationResult", "evaluate"]
