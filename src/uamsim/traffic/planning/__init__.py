"""Strategic access (4D contracts) and the preflight planners that publish 4D plans.

- ``plans``: a 4D plan (positions per simulation step), the closed-form conflict test between
  two step segments, and :class:`PlanIndex`, the (cell, step)-indexed registry of published plan
  segments that every planner queries (never a scan of every plan).
- ``strategic``: the ``strategic`` access control: plans each flight before departure against
  the published plans, publishes the plan or cancels the flight, and lets the simulator fly it.
- ``decoupled``, ``sipp``, ``local``: the planners, registered by name (kind ``planner``).
"""
