"""uamsim: evaluate eVTOL aircraft inside simulated Urban Air Mobility traffic.

Pipeline: traffic (2D UTM simulation) -> dilation (3D mission profiles) ->
performance (vehicle physics) -> report. Each stage reads and writes tables.
"""

__version__ = "0.1.0"
