# Tip-over alert, published on every level change and at a slow heartbeat
# (transient-local QoS, so a late subscriber gets the latest alert).

uint8 LEVEL_OK=0       # no tip-over risk predicted within the horizon
uint8 LEVEL_CAUTION=1  # margin reduced, no lift-off predicted
uint8 LEVEL_WARNING=2  # lift-off of an edge predicted within the horizon
uint8 LEVEL_DANGER=3   # tip-over (point of no return) predicted within the horizon, or an edge lifted now
uint8 LEVEL_STALE=4    # inputs stale, missing or invalid: no valid prediction

std_msgs/Header header   # stamp: time of the prediction that set this level [ROS time]; frame_id: "base_link"
uint8 level              # alert level, one of LEVEL_*
string level_name        # name of the level: "OK", "CAUTION", "WARNING", "DANGER" or "STALE"
float64 time_to_tipover  # [s] time until the point of no return, earliest over both branches and the parameter hypotheses (<= StabilityMargin.time_to_no_return, which is the nominal parameters' only); +inf if none within the horizon; NaN when STALE
string reason            # human-readable reason for the level, e.g. "front-edge lift-off predicted in 1.2 s"
