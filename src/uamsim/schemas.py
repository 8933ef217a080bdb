"""The tables between stages (the data contracts): column names and Arrow types, in one place.

Each stage writes its tables through :func:`conform`, so a column missing or of the wrong
type is caught where it is made, not three stages later.
"""

from __future__ import annotations

import pandas as pd
import pyarrow as pa

F64, I64, I32, STR, BOOL = pa.float64(), pa.int64(), pa.int32(), pa.string(), pa.bool_()
#: field metadata of a column added to a table after its first release: a table written
#: before lacks it, and readers take it as empty (:func:`added_later`, :func:`required_names`)
ADDED_LATER = {b"uamsim.added_later": b"1"}


def added_later(f: pa.Field) -> pa.Field:
    """``f`` marked as added later (readers of an older table fill it with nulls)."""
    return f.with_metadata(ADDED_LATER)


def required_names(schema: pa.Schema) -> list[str]:
    """The columns every table of ``schema`` holds (those not added later)."""
    return [f.name for f in schema if (f.metadata or {}) != ADDED_LATER]

FLIGHTS = pa.schema([
    ("flight_id", I64),
    ("origin_x", F64), ("origin_y", F64),
    ("destination_x", F64), ("destination_y", F64),
    ("desired_departure", F64),   # s; when the flight asked to take off
    ("actual_departure", F64),    # s; NaN if it never took off
    ("arrival", F64),             # s; NaN unless finished
    ("status", STR),              # finished | cancelled | airborne_at_end | grounded_at_end
    ("ideal_length", F64),        # m; straight line origin -> destination
    ("actual_length", F64),       # m; flown path length (NaN if never took off)
    ("valid", BOOL),              # counted in the steady-state metrics
    ("layer", I32),               # altitude layer index (0 in a free airspace)
    ("cruise_altitude", F64),     # m AGL; NaN when the airspace sets none (dilation's default)
])

#: One row per flight per step. Invariant: each sample's velocity carries the flight to its next
#: sample (x[k+1] = x[k] + vx[k] * (t[k+1] - t[k])); the last sample is the destination, v = 0.
TRAJECTORIES = pa.schema([
    ("flight_id", I64), ("t", F64), ("x", F64), ("y", F64), ("vx", F64), ("vy", F64),
])

#: Extra columns of the flights and trajectories a tracks import writes (uamsim.tracks.tables;
#: conform keeps them after the schema's own): docs/tracks.md says what each means.
TRACKS_FLIGHT_EXTRAS = pa.schema([
    ("source_id", STR), ("takeoff_observed", BOOL), ("landing_observed", BOOL),
    ("origin_elevation", F64), ("destination_elevation", F64),   # m; NaN if not observed
])
TRACKS_TRAJECTORY_EXTRAS = pa.schema([("altitude", F64)])       # m, observed

#: Extra columns of the flights table when the scenario has a vertiport model (a vertiport with
#: pads or an elevation; uamsim.traffic.terminal, docs/vertiports.md). Times in s of the run;
#: NaN where they do not apply (no terminal model at that end, no hold, not reached).
VERTIPORT_FLIGHT_EXTRAS = pa.schema([
    ("origin_vertiport", STR), ("destination_vertiport", STR),   # "" if not a vertiport
    ("origin_elevation", F64), ("destination_elevation", F64),   # m MSL; NaN: not given
    ("terminal_entry", F64),      # sequenced at the destination's terminal radius
    ("hold_start", F64), ("hold_join", F64), ("hold_end", F64),  # left the route, orbiting, cleared
    ("hold_time", F64),           # airborne hold (0: cleared at once; to the run's end if held)
    ("cleared", F64),             # cleared to land (pad and stand held from then)
    ("slot", F64),                # earliest 2D arrival when cleared
    ("missed_arrival_slot", BOOL),        # arrived later than slot + slot_tolerance
    ("missed_departure_slots", I32),      # steps it had a pad and a slot but not the access
    ("arrival_procedure", F64), ("departure_procedure", F64),   # the terminals' procedures
])

#: ``vertiports.parquet``: one row per vertiport, over the window [t0, t_end] of the run
VERTIPORTS = pa.schema([
    ("vertiport", STR), ("x", F64), ("y", F64), ("elevation", F64),
    ("pads", I64), ("stands", F64),               # stands: inf without a limit
    ("window_start", F64), ("window_end", F64),
    ("arrivals", I64), ("departures", I64),
    ("arrivals_per_hour", F64), ("departures_per_hour", F64),
    ("pad_utilisation", F64),                     # occupied pad time / (pads x window)
    ("sequenced", I64), ("held", I64),            # arrivals sequenced / of them held
    ("hold_mean", F64), ("hold_p50", F64), ("hold_p95", F64), ("hold_max", F64),
    ("ground_delay_mean", F64), ("ground_delay_p95", F64), ("ground_delay_max", F64),
    ("holding_mean", F64), ("holding_max", I64),  # airborne queue length over time
    ("waiting_mean", F64), ("waiting_max", I64),  # ground queue length over time
    ("missed_arrival_slots", I64), ("missed_departure_slots", I64),
])

#: ``vertiport_queues.parquet``: each terminal vertiport at every step
VERTIPORT_QUEUES = pa.schema([
    ("t", F64), ("vertiport", STR),
    ("holding", I64),        # aircraft holding (flying to a fix or orbiting it)
    ("waiting", I64),        # departures waiting on the ground
    ("pads_busy", I64),      # pads occupied or held for a cleared arrival
    ("stands_used", I64),    # stands occupied or held
])

#: ``pad_operations.parquet``: one row per landing or take-off on a pad
PAD_OPERATIONS = pa.schema([
    ("vertiport", STR), ("pad", I64), ("flight_id", I64),
    ("operation", STR),      # arrival | departure
    ("t_reserved", F64),     # arrival: cleared (pad held from then); departure: = t_start
    ("t_start", F64), ("t_end", F64),   # on the pad
])

#: Extra column of segments (and waypoints3d) when the flights carry elevations: the datum of
#: the segment's altitudes (alt_start, alt_end, z are heights above it), m MSL - the origin's
#: for the departure segments and the cruise, the destination's for the arrival segments (the
#: observed-profile dilation: the mission's reference elevation, uamsim.dilation.observed).
SEGMENT_EXTRAS = pa.schema([("elevation", F64)])
#: Extra column of the timeseries with segments.elevation: altitude above mean sea level, m
#: (``altitude`` stays above the segment's datum); the atmosphere is taken there.
TIMESERIES_EXTRAS = pa.schema([("altitude_msl", F64)])

LOS_EVENTS = pa.schema([
    ("flight_a", I64), ("flight_b", I64),   # flight_a < flight_b
    ("t_start", F64), ("t_end", F64),       # s; interval closer than the minimum separation
    ("min_separation", F64),                # m; closest distance in the episode
])

#: The dilated missions. Within a segment, horizontal speed and vertical speed each vary
#: linearly in time from their start to their end value (constant accelerations), so
#: alt_end - alt_start = (vs_start + vs_end) / 2 * (t_end - t_start) and
#: distance = (speed_start + speed_end) / 2 * (t_end - t_start) for a consistent segment.
SEGMENTS = pa.schema([
    ("mission_id", I64),
    ("seq", I32),                  # 0, 1, 2 ... in flight order
    ("segment", STR),              # hover_climb ... hover_descent (SEGMENT_KINDS)
    ("t_start", F64), ("t_end", F64),
    ("alt_start", F64), ("alt_end", F64),        # m AGL
    ("speed_start", F64), ("speed_end", F64),    # m/s horizontal (no wind: airspeed)
    ("vs_start", F64), ("vs_end", F64),          # m/s vertical, positive up
    ("heading", F64),              # rad, atan2(vy, vx): counter-clockwise from +x (east)
    ("distance", F64),             # m horizontal ground distance
    ("x_start", F64), ("y_start", F64), ("x_end", F64), ("y_end", F64),
    ("flag", STR),                 # "" if kinematically consistent, else why not
    ("note", STR),                 # adjustments made (e.g. end speed taken from the trajectory)
])

#: Optional columns of the segments (conform keeps them after the schema's own), written by the
#: dilation when the scenario has wind or the traffic flew the vehicle's envelope: the wind at
#: each segment's start and end (m/s towards east, north) and the turn rate of the cruise's
#: maneuvers (rad/s, counter-clockwise). Absent: calm air, straight legs (docs/envelope_wind.md).
SEGMENT_AIR = pa.schema([
    ("wind_x_start", F64), ("wind_y_start", F64), ("wind_x_end", F64), ("wind_y_end", F64),
    ("turn_rate", F64),
])

WAYPOINTS3D = pa.schema([
    ("mission_id", I64), ("t", F64), ("x", F64), ("y", F64), ("z", F64),
    ("vx", F64), ("vy", F64), ("vz", F64), ("segment", STR),
])

TIMESERIES = pa.schema([
    ("mission_id", I64), ("seq", I32), ("segment", STR), ("t", F64),
    ("altitude", F64), ("airspeed", F64),
    ("lift_throttle", F64), ("forward_throttle", F64),
    ("power", F64), ("current", F64), ("voltage", F64),
    ("energy", F64), ("soc", F64), ("c_rate", F64),
    ("pitch", F64),                               # rad, body attitude nose up (trim)
    ("lift_motor_current", F64), ("forward_motor_current", F64),   # A per motor
])

#: The limits every segment has a margin to (performance.feasibility.LIMITS), in order: the
#: column margin_<limit> is the fraction of the limit still free - (limit - used) / limit for
#: upper limits, (value - floor) / floor for lower ones (voltage over the cut-off, state of
#: charge over its floor), a stated scale for trim (docs/performance.md) - the smallest over
#: the segment's points. Negative = violated; NaN where the limit does not apply (stall in
#: hover, a rotor group that is off).
MARGIN_LIMITS = (
    "stall", "trim", "lift_throttle", "forward_throttle", "lift_motor_current",
    "forward_motor_current", "lift_esc_current", "forward_esc_current", "voltage", "c_rate",
    "soc", "lift_motor_continuous", "forward_motor_continuous",
)

SEGMENT_RESULTS = pa.schema([
    ("mission_id", I64), ("seq", I32), ("segment", STR),
    ("feasible", BOOL), ("reason", STR),          # "" when feasible
    ("t_fail", F64),                              # s; NaN when feasible
    ("energy_used", F64), ("max_c_rate", F64),
    ("max_lift_throttle", F64), ("max_forward_throttle", F64), ("min_voltage", F64),
    *((f"margin_{k}", F64) for k in MARGIN_LIMITS),
    ("binding_limit", STR),                       # the limit with the smallest margin ("" none)
    ("binding_margin", F64),                      # its margin
])

MISSION_RESULTS = pa.schema([
    ("mission_id", I64), ("feasible", BOOL),
    ("first_failed_segment", STR), ("reason", STR),   # "" when feasible
    ("range", F64), ("energy_used", F64), ("final_voltage", F64), ("final_soc", F64),
    ("binding_limit", STR),       # smallest margin over the mission's segments and reserve
    ("binding_margin", F64),
    ("binding_segment", STR),     # segment kind where it occurs (the last one for reserve)
    ("margin_reserve", F64),      # time-based reserve: endurance left / reserve time - 1
    ("reserve_time_left", F64),   # s of reserve flight left above the battery floor
])

#: ``uamsim sensitivity``: one row per input and direction (the baseline: direction 0).
SENSITIVITY = pa.schema([
    ("input", STR), ("label", STR),
    ("path", STR),                   # dotted path(s) into the vehicle file, ", "-separated
    ("direction", I32),              # -1 or +1 (0: the baseline row)
    ("step", F64),                   # fraction the input moved by (0.1 = 10 %)
    ("baseline_value", F64), ("value", F64),   # SI, of the first path; NaN on the baseline
    ("missions", STR),               # "run" (segments.parquet) or "re-dilated"
    ("n_missions", I64), ("feasible", I64),
    ("to_feasible", I64), ("to_infeasible", I64),   # verdicts flipped vs the baseline
    ("energy_change", F64),          # relative, over the missions feasible in both
    ("reasons", STR),                # JSON {reason: infeasible missions}
    ("binding_limits", STR),         # JSON {binding limit: missions} ("{}" if not evaluated)
    # the baseline vehicle (the same on every row): its name, file and id (the hash of its
    # validated values, uamsim.performance.stage.vehicle_hash); absent from tables written
    # before they were added, read as empty
    added_later(pa.field("vehicle", STR)), added_later(pa.field("vehicle_file", STR)),
    added_later(pa.field("vehicle_hash", STR)),
])

SEGMENT_KINDS = (
    "hover_climb", "transition_climb", "departure_terminal", "accel_climb", "cruise",
    "decel_descent", "arrival_terminal", "transition_descent", "hover_descent",
)


def conform(df: pd.DataFrame, schema: pa.Schema) -> pa.Table:
    """Select and cast ``df``'s columns to ``schema`` (extra columns kept after them)."""
    missing = [n for n in schema.names if n not in df.columns]
    if missing:
        raise ValueError(f"table lacks column(s) {missing}")
    extra = [c for c in df.columns if c not in schema.names]
    table = pa.Table.from_pandas(df[list(schema.names) + extra], preserve_index=False)
    fields = list(schema) + [table.schema.field(c) for c in extra]
    return table.cast(pa.schema(fields))
