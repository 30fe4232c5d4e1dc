# Summary of one recorded demonstration segment (paper section 5): the scene cloud captured at
# "look" and the motion recorded between "start" and "stop".

# Demonstration id (shared by all segments of one demonstration).
string id
# Task name, e.g. "overhand_knot".
string task
# Index of the segment within its demonstration (0-based).
uint32 segment_index
# The arms that moved in this segment, e.g. ["left", "right"].
string[] arms_used
# True if the task is complete after this segment.
bool is_done
# True if this segment recovers from a failure rather than following the nominal sequence.
bool is_recovery
# When the segment was recorded.
builtin_interfaces/Time created
# Number of points of the look cloud.
uint32 num_points
# Duration of the recorded motion, seconds.
float64 duration
